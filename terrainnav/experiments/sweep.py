"""A sweep over the blockage probability p (Tables III and IV): units, table rows, columns."""

from __future__ import annotations

from ..pool import run_units
from ..records import summarize
from ..seeds import derived_seed
from .output import SP_BASELINES, fmt, fmt_pct, gain_pct, run_counts
from .units import draw_block, environment_scenario, simulate_unit


def agent_key(agent: str) -> str:
    """Column prefix of an agent: ``sp``, ``sp_random``, ``lambda0``, ``lambda3``...

    >>> agent_key("lambda=3"), agent_key("sp:ties=random")
    ('lambda3', 'sp_random')
    """
    return agent.replace(":ties=random", "_random").replace("=", "")


def agent_label(agent: str, sep: str = " = ") -> str:
    """``SP``, ``SP (random ties)`` or ``λ = 3``, as the tables write them.

    >>> agent_label("sp:ties=random"), agent_label("lambda=3", "=")
    ('SP (random ties)', 'λ=3')
    """
    base, _, ties = agent.partition(":ties=")
    label = "SP" if base == "sp" else base.replace("lambda=", f"λ{sep}")
    return f"{label} (random ties)" if ties == "random" else label


def gain_columns(agents) -> list:
    """``(agent, baseline)`` of every gain a table reports: each λ agent against each SP of ``agents``."""
    bases = [b for b in SP_BASELINES if b in agents]
    return [(a, b) for a in agents if a.startswith("lambda=") for b in bases]


def gain_key(agent: str, base: str) -> str:
    """Table key of ``agent``'s gain over ``base``: ``lambda3_gain_sp``, ``lambda3_gain_sp_random``."""
    return f"{agent_key(agent)}_gain_{agent_key(base)}"


def p_sweep(kind: str, env: dict, ps, agents, paper: dict, *, trials: int, seed: int, preset: str,
            jobs: int, dask, progress: bool, chunk: int, desc: str):
    """Fly ``agents`` on scenario recipe ``(kind, {**env, "p": p})`` for each ``p`` of ``ps``.

    Every agent flies the same ``trials`` realisations at a given p (the block
    keyed ``(0, p index)``); work units are chunks of ``chunk`` realisations
    for one agent, keyed ``(1, p index, agent index, first trial)``.  Returns
    ``(rows, records)``: one table row per p (``<agent>_mean/_std``, the
    paper's values from ``paper[p]`` -- a tuple of (mean, std) per agent, the
    first ones; agents past its end have no paper value --, each λ agent's
    gain in percent over each SP of ``agents`` (:func:`gain_columns`),
    ``n_runs``, ``n_trials``, ``n_failed``) and the trial records sorted by
    (p, trial, agent).
    """
    units = []
    for pi, p in enumerate(ps):
        spec = (kind, {**env, "p": float(p)})
        real = draw_block(environment_scenario(*spec), trials, seed, 0, pi)
        for ai, agent in enumerate(agents):
            for k in range(0, trials, chunk):
                units.append({"scenario": spec, "agents": [agent], "realizations": real[k:k + chunk],
                              "seed": derived_seed(seed, 1, pi, ai, k), "trial0": k, "preset": preset,
                              "extra": {"p": float(p), "map": kind}})
    parts = run_units(simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc=desc)
    records = sorted((r for part in parts for r in part),
                     key=lambda r: (r.extra["p"], r.trial, agents.index(r.agent)))
    summ = {(r["p"], r["agent"]): r for r in summarize(records, by=("p", "agent"))}
    rows = []
    for p in ps:
        p = float(p)
        row = {"p": p}
        for ai, agent in enumerate(agents):
            s = summ[(p, agent)]
            row[f"{agent_key(agent)}_mean"], row[f"{agent_key(agent)}_std"] = s["mean"], s["std"]
            if p in paper and ai < len(paper[p]):
                row[f"paper_{agent_key(agent)}_mean"], row[f"paper_{agent_key(agent)}_std"] = paper[p][ai]
        for agent, base in gain_columns(agents):
            row[gain_key(agent, base)] = gain_pct(summ[(p, base)]["mean"], summ[(p, agent)]["mean"])
        first = run_counts(summ[(p, agents[0])])
        row["n_runs"] = first["n_runs"]
        row["n_trials"] = first["n_trials"]
        row["n_failed"] = sum(run_counts(summ[(p, a)])["n_failed"] for a in agents)
        rows.append(row)
    return rows, records


def p_sweep_columns(agents, n_paper=None) -> list:
    """Table columns of a :func:`p_sweep`: p, each agent's μ and σ, each λ's gain over each SP,
    Num. Runs, the paper's μ (of the first ``n_paper`` agents, default all)."""
    cols = [("p", "p", lambda x: f"{x:g}")]
    for agent in agents:
        label = agent_label(agent)
        cols += [(f"{agent_key(agent)}_mean", f"{label} μ", fmt), (f"{agent_key(agent)}_std", f"{label} σ", fmt)]
    cols += [(gain_key(a, b), f"{agent_label(a, '=')} gain vs {agent_label(b)}", fmt_pct)
             for a, b in gain_columns(agents)]
    cols += [("n_runs", "Num. Runs", str)]
    cols += [(f"paper_{agent_key(a)}_mean", f"paper {agent_label(a, '=')} μ", fmt)
             for a in list(agents)[:n_paper]]
    return cols
