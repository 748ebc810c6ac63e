"""Stronger baselines: every agent against the Bayes-optimal policy where it can be computed.

Maps (full run; ``--quick`` in brackets):

- ``plateau-6``: the plateau map with 6 chokepoints, p = 0.5, 200 realisations [4];
- ``procedural-small``: 6 generated plateau maps (``standard``, size 12), each
  kept to 10 of its chokepoints drawn at random, 100 realisations each [1 map
  kept to 6, 3 realisations];
- ``plateau-18``: the full plateau map (18 chokepoints), 128 realisations [8
  chokepoints, 2 realisations];
- ``terrain``: the natural-terrain map (64 x 64, p = 0.5), 50 realisations
  [the 20 x 20 quick map, 2 realisations].

Agents: ``optimal`` (on the first two only), SP under both tie rules, λ = 1,
λ = 3, λ tuned (``tune_lambda`` on a stream of its own, never on the
realisations scored), RPP, HOP and ORO (K = 32).  The optimal agent is used
only when this installation has it (:func:`optimal_available`); otherwise its
rows say so.

Reported per map and agent, over the connected realisations (every agent
flies the same ones): the expected cost with its 95 % Student-t interval,
the optimality gap ``(agent - optimal) / optimal`` with a paired 95 %
interval where the optimum exists, the gain over SP under each tie rule
``(SP - agent) / SP`` (paired intervals), and the planning time per mission.
Outputs: ``table.md``/``table.csv``, ``trials.csv``, ``baselines.png`` (cost
and interval per agent, one panel per map) and ``run.json`` (with the tuned
λ of each map).
"""

from __future__ import annotations

import importlib.util
from dataclasses import replace

import numpy as np

from .. import plot
from ..pool import run_units
from ..records import summarize
from ..seeds import derived_seed, stream
from .baseline_stats import agent_rows, row_columns, with_text
from .output import Clock, prepare_out_dir, write_run_json, write_table, write_trials
from .units import draw_block, environment_scenario

AGENTS = ("optimal", "sp", "sp:ties=random", "lambda=1", "lambda=3", "lambda=tuned", "rpp", "hop", "oro")
#: Maps on which the optimal policy is computed.
OPTIMAL_MAPS = ("plateau-6", "procedural-small")
#: λ grid of the tuner.
TUNE_LAMBDAS = (0.5, 1, 2, 3, 5, 8)


def optimal_available() -> bool:
    """True when this installation has the optimal agent (``terrainnav.planning.optimal``)."""
    return importlib.util.find_spec("terrainnav.planning.optimal") is not None


def map_plan(quick: bool, trials=None) -> list:
    """The maps of a run: dicts with ``name``, ``recipe`` (see :func:`baseline_scenario`), ``trials``, ``optimal``."""
    def t(full, small):
        return int(trials) if trials is not None else (small if quick else full)

    from .terrain import FULL, QUICK

    maps = [{"name": "plateau-6", "recipe": ("plateau", {"p": 0.5, "n_chokepoints": 6}, None), "trials": t(200, 4)}]
    for i in range(1 if quick else 6):
        keep = (6 if quick else 10, i)
        maps.append({"name": "procedural-small", "index": i,
                     "recipe": ("procedural", {"category": "standard", "size": 12, "map_seed": 1000 + i}, keep),
                     "trials": t(100, 3)})
    maps.append({"name": "plateau-18", "recipe": ("plateau", {"p": 0.5, "n_chokepoints": 8 if quick else 18}, None),
                 "trials": t(128, 2)})
    maps.append({"name": "terrain", "recipe": ("terrain", {**(QUICK if quick else FULL), "p": 0.5}, None),
                 "trials": t(50, 2)})
    for m in maps:
        m["optimal"] = m["name"] in OPTIMAL_MAPS
        m.setdefault("index", 0)
    return maps


_KEPT: dict = {}


def baseline_scenario(recipe):
    """The scenario of a recipe ``(kind, kwargs, keep)``: :func:`~.units.environment_scenario`, and with
    ``keep = (n, i)`` only ``n`` of its obstacles, drawn from ``stream(n, i)`` (cached per process)."""
    kind, kwargs, keep = recipe
    s = environment_scenario(kind, kwargs)
    if keep is None:
        return s
    key = (id(s), tuple(keep))
    got = _KEPT.get(key)
    if got is None:
        n, i = keep
        idx = np.sort(stream(int(n), int(i)).choice(s.n_obstacles, size=min(int(n), s.n_obstacles), replace=False))
        got = replace(s, obstacles=tuple(s.obstacles[j] for j in idx), name=f"{s.name}-keep{len(idx)}",
                      meta={**s.meta, "kept_obstacles": idx.tolist()})
        _KEPT[key] = (s, got)
        return got
    return got[1]


def _agent(spec, scenario, tuned):
    from ..planning.agents import RewardAgent, make_agent

    if spec == "lambda=tuned":
        return RewardAgent(tuned, name=spec)
    a = make_agent(spec, scenario)
    a.name = spec
    return a


def baseline_unit(unit: dict) -> list:
    """Worker: fly ``unit["agent"]`` over ``unit["realizations"]`` on the unit's map."""
    from ..simulate import simulate

    scen = baseline_scenario(unit["recipe"])
    agent = _agent(unit["agent"], scen, unit.get("tuned"))
    real = [tuple(r) for r in unit["realizations"]]
    recs = simulate(scen, [agent], realizations=real, seed=int(unit["seed"]), jobs=1)
    return [r.replace(trial=int(unit["trial0"]) + r.trial, extra=dict(unit["extra"])) for r in recs]


def tune(scenario, seed, quick):
    """λ chosen by the project's tuner for ``scenario`` (seeded apart from the scored realisations)."""
    from ..tuning import tune_lambda

    res = tune_lambda(scenario, lambdas=(1, 3) if quick else TUNE_LAMBDAS, trials=4 if quick else 48,
                      min_trials=2 if quick else 12, seed=seed, robustness=False)
    return float(res.chosen_lambda)


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper", trials=None,
        chunk=25, agents=None, rpp_limit=None, **options) -> dict:
    """Run the baselines comparison into ``out_dir``; returns the ``run.json`` dict.

    ``preset`` is accepted for the CLI's sake; every agent here runs the
    paper's method choices.  ``rpp_limit`` (default none) flies RPP only on
    maps with at most that many obstacles (its time grows as ``2**N``); its
    rows elsewhere say so.
    """
    clock = Clock()
    out = prepare_out_dir(out_dir)
    agents = list(AGENTS if agents is None else agents)
    has_optimal = optimal_available()
    maps = map_plan(quick, trials)
    units, info, skipped = [], [], {}
    for mi, m in enumerate(maps):
        scen = baseline_scenario(m["recipe"])
        real = draw_block(scen, m["trials"], seed, 30, mi)
        tuned = tune(scen, derived_seed(seed, 31, mi), quick) if "lambda=tuned" in agents else None
        label = m["name"] if m["name"] != "procedural-small" else f"procedural-small-{m['index']}"
        info.append({"map": label, "group": m["name"], "obstacles": scen.n_obstacles, "nodes": scen.graph.n_nodes,
                     "trials": m["trials"], "tuned_lambda": tuned})
        for ai, agent in enumerate(agents):
            if agent == "optimal" and not (m["optimal"] and has_optimal):
                continue
            if agent == "rpp" and rpp_limit is not None and scen.n_obstacles > rpp_limit:
                skipped[(m["name"], agent)] = f"not run: {scen.n_obstacles} obstacles, over rpp_limit={rpp_limit}"
                continue
            for k in range(0, m["trials"], chunk):
                units.append({"recipe": m["recipe"], "agent": agent, "realizations": real[k:k + chunk],
                              "seed": derived_seed(seed, 32, mi, ai, k), "trial0": k, "tuned": tuned,
                              "extra": {"map": label, "group": m["name"], "p": float(scen.obstacles[0].p)}})
    parts = run_units(baseline_unit, units, jobs=jobs, dask=dask, progress=progress, desc="baselines")
    order = {a: i for i, a in enumerate(agents)}
    maporder = {d["map"]: i for i, d in enumerate(info)}
    records = sorted((r for part in parts for r in part),
                     key=lambda r: (maporder[r.extra["map"]], r.trial, order[r.agent]))
    write_trials(out, records)
    rows = with_text(agent_rows(records, info, agents, has_optimal, skipped))
    notes = ["Expected cost over the connected realisations (every agent on the same ones), 95 % Student-t "
             "interval; gap = (agent − optimal) / optimal and gains = (SP − agent) / SP are paired over "
             "realisations; ms = planning time per mission.",
             "procedural-small rows pool the maps of the group (the gap is paired within each map).",
             "Tuned λ per map: " + ", ".join(f"{d['map']} {d['tuned_lambda']:g}" for d in info
                                            if d["tuned_lambda"] is not None) + "."]
    if not has_optimal:
        notes.append("optimal: not run (this installation has no terrainnav.planning.optimal).")
    write_table(out, rows, row_columns(), title=f"Baselines — expected cost, optimality gap and gains over SP "
                                                f"({'quick' if quick else 'full'} run)", notes=notes)
    plot.baselines_figure(rows, out / "baselines.png")
    return write_run_json(out, "baselines", seed=seed, quick=quick, clock=clock,
                          options={"agents": agents, "jobs": jobs, "dask": dask, "chunk": chunk,
                                   "trials": trials, "rpp_limit": rpp_limit, **options},
                          extra={"maps": info, "optimal": has_optimal,
                                 "summary": summarize(records, by=("group", "agent"))})
