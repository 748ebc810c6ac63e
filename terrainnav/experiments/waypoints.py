"""Tours through waypoints: SP against λ = 1 and λ = 3, given order against best order, tours against single legs.

On the plateau map and on natural terrain, tours through 2, 3 and 4
waypoints (drawn reproducibly, :func:`draw_tours`) are flown by SP, λ = 1 and
λ = 3 on the same realisations, in the order drawn (``given``) and in the
order of least expected tour cost on the prior (``best``,
:func:`terrainnav.planning.order.order_waypoints`).  Each tour's legs are
also flown one by one as separate missions (``mode = legs``: a fresh agent
with no memory at every stop), so the table can say whether carried-over
observations make λ > 0 pay more on tours than on single legs: the relative
gain of λ over SP on the tour, against the gain on its legs flown
separately (the legs' costs summed per trial).

Full run (about 6 minutes of one core): the plateau map with 18
chokepoints and the default DEM at 32 x 32 (``size`` for another), p = 0.5,
4 tours per waypoint count, 24 realisations.  ``--quick``: the
quick maps of the plateau and terrain experiments, one tour per waypoint
count, 2 realisations.

``trials.csv`` has a row per agent, trial and flight: ``mode`` (``tour`` or
``legs``), ``leg`` (the leg flown alone, ``-1`` for a tour), ``tour`` (its
number on its map), ``n_waypoints``, ``order`` and ``map``, then the tour
columns of :mod:`terrainnav.records`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..pool import run_units
from ..seeds import derived_seed, stream
from .output import Clock, prepare_out_dir, write_run_json, write_table, write_trials
from .units import agent_specs, draw_block, environment_scenario

AGENTS = ("sp", "lambda=1", "lambda=3")
ORDERS = ("given", "best")
COUNTS = (2, 3, 4)
#: The maps: scenario recipes ``(kind, kwargs)`` without ``p``, full and quick.
MAPS = {"plateau": (("plateau", {"n_chokepoints": 18}), ("plateau", {"n_chokepoints": 6})),
        "terrain": (("terrain", {"size": 32, "max_range": 30.0}), ("terrain", {"size": 20, "max_range": 10.0}))}


def draw_tours(scenario, counts, per_count, rng) -> list:
    """Waypoint tuples, ``per_count`` for each number of waypoints in ``counts``, drawn from ``rng`` in turn.

    Waypoints are nodes away from the start, the goal and the obstacles (no
    node of an obstacle's edges), each at least ``max(2, size / 6)`` cells
    (Chebyshev) from the other stops of its tour, and reachable from the
    start; drawn uniformly among those, in visiting order.

    >>> from terrainnav.envs import plateau_map
    >>> s = plateau_map(n_chokepoints=6)
    >>> [len(t) for t in draw_tours(s, (2, 3), 1, np.random.default_rng(0))]
    [2, 3]
    """
    from ..errors import InvalidParameterError
    from ..planning.sampling import shortest_distances

    g = scenario.graph
    rc = g.node_rc
    banned = np.zeros(g.n_nodes, dtype=bool)
    for o in scenario.obstacles:
        banned[g.edges[o.edges].ravel()] = True
    dist = shortest_distances(g, scenario.start)
    ok = ~banned & np.isfinite(dist)
    ok[[scenario.start, scenario.goal]] = False
    gap = max(2, int(max(g.grid_shape) // 6))
    tours = []
    for k in counts:
        for _ in range(per_count):
            for _attempt in range(200):
                stops = [scenario.start, scenario.goal]
                picks = []
                for _j in range(k):
                    far = ok & np.all(np.abs(rc[:, None, :] - rc[stops][None, :, :]).max(axis=2) >= gap, axis=1)
                    cand = np.flatnonzero(far)
                    if not len(cand):
                        break
                    v = int(rng.choice(cand))
                    picks.append(v)
                    stops.append(v)
                if len(picks) == k:
                    break
            else:
                raise InvalidParameterError(f"could not draw {k} waypoints {gap} cells apart on this map")
            tours.append(tuple(picks))
    return tours


def tour_unit(unit: dict) -> list:
    """Worker: the unit's agents on its realisations, on its map with its start, goal and waypoints.

    ``unit`` keys: ``scenario`` (recipe), ``start``, ``goal``, ``waypoints``,
    ``agents``, ``realizations``, ``seed``, ``preset``, ``extra``.
    """
    from ..simulate import simulate

    base = environment_scenario(*unit["scenario"])
    s = replace(base, start=int(unit["start"]), goal=int(unit["goal"]),
                waypoints=tuple(int(w) for w in unit["waypoints"]))
    real = [tuple(r) for r in unit["realizations"]]
    specs = agent_specs(unit["agents"], unit.get("preset", "paper"))
    names = dict(zip(specs, unit["agents"]))
    recs = simulate(s, specs, trials=len(real), seed=int(unit["seed"]), realizations=real, jobs=1)
    extra = {"preset": unit.get("preset", "paper"), **unit.get("extra", {})}
    return [r.replace(agent=names.get(r.agent, r.agent), extra=extra) for r in recs]


def plan_units(maps, *, quick, trials, seed, p, per_count, counts, preset, orders=ORDERS, size=None):
    """Work units and tour descriptions of a run (see the module docstring); ``size`` overrides the terrain's."""
    from ..planning.order import order_waypoints

    units, tours = [], []
    for mi, name in enumerate(maps):
        kind, kw = MAPS[name][1 if quick else 0]
        if kind == "terrain" and size is not None:
            kw = {**kw, "size": int(size)}
        spec = (kind, {**kw, "p": float(p)})
        base = environment_scenario(*spec)
        real = draw_block(base, trials, seed, 0, mi)
        for ti, wps in enumerate(draw_tours(base, counts, per_count, stream(derived_seed(seed, 2, mi)))):
            for oi, order in enumerate(orders):
                chosen = order_waypoints(base.with_waypoints(wps), order)
                stops = (base.start, *chosen.order, base.goal)
                tours.append({"map": name, "tour": ti, "n_waypoints": len(wps), "order": order,
                              "waypoints": [int(w) for w in chosen.order],
                              "expected_cost": float(chosen.expected_cost)})
                flights = [("tour", -1, stops)] + [("legs", k, stops[k:k + 2]) for k in range(len(stops) - 1)]
                for fi, (mode, leg, fstops) in enumerate(flights):
                    extra = {"map": name, "p": float(p), "tour": ti, "n_waypoints": len(wps), "order": order,
                             "mode": mode, "leg": leg}
                    units.append({"scenario": spec, "start": fstops[0], "goal": fstops[-1],
                                  "waypoints": list(fstops[1:-1]), "agents": list(AGENTS), "realizations": real,
                                  "seed": derived_seed(seed, 1, mi, ti, oi, fi), "preset": preset, "extra": extra})
    return units, tours


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper", trials=None, p=0.5,
        per_count=None, counts=COUNTS, maps=tuple(MAPS), orders=ORDERS, size=None, **options) -> dict:
    """Run the waypoints experiment into ``out_dir``; returns the ``run.json`` dict."""
    from ..plot import waypoints_figure
    from .tours import summarize_tours, table_columns

    clock = Clock()
    out = prepare_out_dir(out_dir)
    trials = (2 if quick else 24) if trials is None else int(trials)
    per_count = (1 if quick else 4) if per_count is None else int(per_count)
    units, tours = plan_units(list(maps), quick=quick, trials=trials, seed=seed, p=p, per_count=per_count,
                              counts=tuple(counts), preset=preset, orders=tuple(orders), size=size)
    parts = run_units(tour_unit, units, jobs=jobs, dask=dask, progress=progress, desc="waypoints")
    key = {name: i for i, name in enumerate(AGENTS)}
    maps, orders = list(maps), list(orders)
    records = sorted((r for part in parts for r in part),
                     key=lambda r: (maps.index(r.extra["map"]), r.extra["tour"], orders.index(r.extra["order"]),
                                    r.extra["mode"] != "tour", r.extra["leg"], r.trial, key[r.agent]))
    write_trials(out, records)
    rows, overall = summarize_tours(records, AGENTS, tours)
    write_table(out, rows, table_columns(AGENTS),
                title=f"Waypoints — tours against single legs, p = {p:g}, {trials} realisations "
                      f"(preset {preset})",
                notes=["gain = 1 - mean cost of λ / mean cost of SP, over the trials whose every leg is connected; "
                       "'tour' flies the stops as one mission (observations carried over), 'legs' flies each leg "
                       "as its own mission (no memory) and sums their costs.",
                       "Order 'best' is the order of least expected tour cost on the prior."])
    waypoints_figure(rows, out / "gains.png")
    return write_run_json(out, "waypoints", seed=seed, quick=quick, clock=clock,
                          options={"trials": trials, "p": p, "per_count": per_count, "counts": list(counts),
                                   "maps": list(maps), "orders": list(orders), "size": size, "preset": preset,
                                   "jobs": jobs, "dask": dask, **options},
                          extra={"tours": tours, "overall": overall})
