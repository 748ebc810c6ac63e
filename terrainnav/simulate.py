"""Many missions: every agent on the same realisations, optionally in parallel.

Randomness (bit-for-bit reproducible, independent of ``jobs``):

- trial ``t``'s realisation is drawn with ``default_rng(SeedSequence(seed,
  spawn_key=(0, t)))`` from the obstacle probabilities (unless given);
- agent ``a`` on trial ``t`` gets ``default_rng(SeedSequence(seed,
  spawn_key=(1, t, crc32(a.name))))``, so an agent's result on a trial does
  not depend on which other agents run, on their order, or on ``jobs``.

Every column of the trials CSV except ``plan_ms`` (wall time) is therefore
identical for ``jobs=1`` and ``jobs=N``.

A realisation that disconnects start from goal is kept and flagged
(``connected=False``, ``reached=False``); :func:`summarize` counts such runs
and leaves them out of the means, like the paper's "Num. Runs".
"""

from __future__ import annotations

import csv
import json
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_open, read_json
from ._validation import check_positive_int
from .errors import InvalidScenarioError
from .mission import run_mission
from .planning.agents import make_agent

#: Trials CSV columns: DESIGN's seven, then extras.
COLUMNS = ("trial", "agent", "cost", "steps", "replans", "plan_ms", "reached",
           "connected", "true_cost", "status", "vantage_points", "blocked")


@dataclass
class Trial:
    """One agent on one realisation (a row of the trials CSV)."""

    trial: int
    agent: str
    cost: float
    steps: int
    replans: int
    plan_ms: float
    reached: bool
    connected: bool
    true_cost: float
    status: str
    vantage_points: int
    blocked: tuple
    mission: object = field(default=None, repr=False, compare=False)

    def row(self) -> dict:
        return {"trial": self.trial, "agent": self.agent, "cost": repr(float(self.cost)), "steps": self.steps,
                "replans": self.replans, "plan_ms": f"{self.plan_ms:.3f}", "reached": int(self.reached),
                "connected": int(self.connected), "true_cost": repr(float(self.true_cost)),
                "status": self.status, "vantage_points": self.vantage_points,
                "blocked": ";".join(str(i) for i in self.blocked)}


def realization_rng(seed: int, trial: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0, int(trial))))


def agent_rng(seed: int, trial: int, name: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(1, int(trial),
                                                                             zlib.crc32(name.encode()))))


def draw_realizations(scenario, trials: int, seed: int) -> list:
    """``trials`` realisations (tuples of blocked obstacle indices) from the obstacle probabilities."""
    trials = check_positive_int(trials, "trials")
    return [scenario.draw_realization(realization_rng(seed, t)) for t in range(trials)]


def check_realizations(realizations, scenario, source="realizations") -> list:
    """Validate a list of realisations against ``scenario``'s obstacles."""
    if not isinstance(realizations, (list, tuple)):
        raise InvalidScenarioError(f"{source}: must be a list of trials, each a list of obstacle indices")
    out = []
    k = scenario.n_obstacles
    for t, r in enumerate(realizations):
        if not isinstance(r, (list, tuple)) or not all(
                isinstance(i, (int, np.integer)) and not isinstance(i, bool) for i in r):
            raise InvalidScenarioError(f"{source}: trial {t} must be a list of obstacle indices")
        bad = [int(i) for i in r if not 0 <= int(i) < k]
        if bad:
            raise InvalidScenarioError(f"{source}: trial {t} names obstacle {bad[0]}; "
                                       f"the scenario has {k} (0..{k - 1})")
        out.append(tuple(sorted({int(i) for i in r})))
    if not out:
        raise InvalidScenarioError(f"{source}: holds no trials")
    return out


def load_realizations(path, scenario) -> list:
    """Read a realizations JSON file (a list of trials, each a list of obstacle indices)."""
    data = read_json(path, "realizations", InvalidScenarioError)
    return check_realizations(data, scenario, str(Path(path)))


def save_realizations(realizations, path) -> None:
    with atomic_open(path, "w") as fh:
        json.dump([list(map(int, r)) for r in realizations], fh)


def _run_trial(scenario, agents, seed, t, real, max_steps, keep):
    out = []
    for a in agents:
        m = run_mission(scenario, real, a, agent_rng(seed, t, a.name), max_steps=max_steps)
        out.append(Trial(t, a.name, m.cost, m.steps, m.replans, m.plan_ms, m.reached, m.connected,
                         m.true_cost, m.status, len(m.vantage_points), tuple(real), m if keep else None))
    return out


_WORKER = {}


def _worker_init(scenario, specs, seed, max_steps, keep):
    _WORKER.update(scenario=scenario, agents=_build_agents(specs, scenario), seed=seed,
                   max_steps=max_steps, keep=keep)


def _worker_run(job):
    t, real = job
    w = _WORKER
    return _run_trial(w["scenario"], w["agents"], w["seed"], t, real, w["max_steps"], w["keep"])


def _build_agents(specs, scenario):
    agents = []
    for s in specs:
        agents.append(make_agent(s, scenario) if isinstance(s, str) else s)
    names = [a.name for a in agents]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"agent name {sorted(dup)[0]!r} appears twice; names must be unique")
    return agents


def simulate(scenario, agent_specs, *, trials=None, seed=0, realizations=None, jobs=1, progress=False,
             max_steps=None, keep_missions=False) -> list:
    """Run every agent on the same realisations.

    Parameters
    ----------
    scenario : Scenario
    agent_specs : list of str or Agent
        Names as :func:`~terrainnav.planning.agents.make_agent` reads them
        (``"sp"``, ``"lambda=3"``, ``"rpp"``) or agent objects (unique names).
    trials : int, optional
        Number of trials (default: all given ``realizations``; required without them).
    seed : int
        Seed of every draw (see the module docstring).
    realizations : list of list of int, optional
        Blocked obstacle indices per trial; drawn from the probabilities when None.
    jobs : int
        Worker processes (results do not depend on it, except ``plan_ms``).
    progress : bool
        Show a progress bar on stderr.
    max_steps : int, optional
        Per-mission step limit (see ``run_mission``).
    keep_missions : bool
        Attach each :class:`~terrainnav.mission.Mission` to its record.

    Returns
    -------
    list of Trial
        Ordered by trial, then by agent as given.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario, Obstacle
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 2.0, 2.0])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.5),))
    >>> rows = simulate(s, ["sp", "lambda=1"], realizations=[[0], []], seed=1)
    >>> [(r.trial, r.agent, r.cost) for r in rows]
    [(0, 'sp', 6.0), (0, 'lambda=1', 6.0), (1, 'sp', 2.0), (1, 'lambda=1', 2.0)]
    """
    seed = int(seed)
    jobs = check_positive_int(jobs, "jobs")
    if isinstance(agent_specs, str):
        agent_specs = [agent_specs]
    agent_specs = list(agent_specs)
    if not agent_specs:
        raise ValueError("no agents given")
    agents = _build_agents(agent_specs, scenario)
    if realizations is None:
        if trials is None:
            raise ValueError("give trials (a number) or realizations")
        reals = draw_realizations(scenario, trials, seed)
    else:
        reals = check_realizations(realizations, scenario)
        if trials is not None:
            trials = check_positive_int(trials, "trials")
            if trials > len(reals):
                raise ValueError(f"trials={trials} but only {len(reals)} realizations were given")
            reals = reals[:trials]
    jobs_list = list(enumerate(reals))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs_list), unit="trial", desc="simulate", leave=False)
    results = []
    try:
        if jobs == 1 or len(jobs_list) == 1:
            for t, real in jobs_list:
                results.extend(_run_trial(scenario, agents, seed, t, real, max_steps, keep_missions))
                if bar is not None:
                    bar.update(1)
        else:
            results = _parallel(scenario, agent_specs, seed, jobs_list, jobs, max_steps, keep_missions, bar)
    finally:
        if bar is not None:
            bar.close()
    order = {a.name: i for i, a in enumerate(agents)}
    results.sort(key=lambda r: (r.trial, order[r.agent]))
    return results


def _parallel(scenario, specs, seed, jobs_list, jobs, max_steps, keep, bar):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # fork shares the scenario (lazy visibility holds closures) without pickling it
    method = "fork" if "fork" in mp.get_all_start_methods() else None
    ctx = mp.get_context(method)
    out = []
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init,
                             initargs=(scenario, specs, seed, max_steps, keep)) as ex:
        for rows in ex.map(_worker_run, jobs_list, chunksize=max(1, len(jobs_list) // (4 * jobs))):
            out.extend(rows)
            if bar is not None:
                bar.update(1)
    return out


def write_trials_csv(records, path) -> None:
    """Write the trials CSV (``COLUMNS``) atomically."""
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for r in records:
            w.writerow(r.row())


def read_trials_csv(path) -> list:
    """Read a trials CSV back into :class:`Trial` records."""
    p = Path(path)
    try:
        fh = open(p, newline="")
    except OSError as err:
        raise InvalidScenarioError(f"{p}: cannot read trials CSV: {err.strerror or err}") from err
    with fh:
        rd = csv.DictReader(fh)
        missing = [c for c in COLUMNS[:7] if c not in (rd.fieldnames or [])]
        if missing:
            raise InvalidScenarioError(f"{p}: not a trials CSV (missing column {missing[0]!r})")
        out = []
        for row in rd:
            out.append(Trial(int(row["trial"]), row["agent"], float(row["cost"]), int(row["steps"]),
                             int(row["replans"]), float(row["plan_ms"]), row["reached"] in ("1", "True"),
                             row.get("connected", "1") in ("1", "True"),
                             float(row.get("true_cost") or "nan"), row.get("status", ""),
                             int(row.get("vantage_points") or 0),
                             tuple(int(i) for i in (row.get("blocked") or "").split(";") if i)))
    return out


def summarize(records) -> list:
    """One row per agent (in first-seen order): means over connected runs only.

    Keys: ``agent, runs`` (connected trials), ``disconnected``, ``unreached``
    (connected but not reached; 0 unless a step limit hit), ``mean, std``
    (population std) of realised cost, ``mean_plan_ms``, ``mean_replans``.
    """
    by = {}
    for r in records:
        by.setdefault(r.agent, []).append(r)
    rows = []
    for name, rs in by.items():
        ok = [r for r in rs if r.connected and r.reached]
        cost = np.array([r.cost for r in ok], dtype=np.float64)
        rows.append({
            "agent": name,
            "runs": sum(r.connected for r in rs),
            "disconnected": sum(not r.connected for r in rs),
            "unreached": sum(r.connected and not r.reached for r in rs),
            "mean": float(cost.mean()) if len(cost) else math.nan,
            "std": float(cost.std()) if len(cost) else math.nan,
            "mean_plan_ms": float(np.mean([r.plan_ms for r in ok])) if ok else math.nan,
            "mean_replans": float(np.mean([r.replans for r in ok])) if ok else math.nan,
        })
    return rows


def format_summary(rows) -> str:
    """The summary table as text."""
    head = f"{'agent':<16} {'runs':>6} {'cut off':>8} {'mean cost':>11} {'std':>9} {'plan ms':>10} {'replans':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['agent']:<16} {r['runs']:>6d} {r['disconnected']:>8d} {r['mean']:>11.3f} "
                     f"{r['std']:>9.3f} {r['mean_plan_ms']:>10.2f} {r['mean_replans']:>8.2f}")
    if any(r["unreached"] for r in rows):
        lines.append("warning: some connected runs did not reach the goal (step limit)")
    return "\n".join(lines)
