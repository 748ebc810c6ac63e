"""Where a mission's scenario comes from: a scenario file, or a map with a start, a goal and obstacles.

:func:`load_source` reads either kind of file; :func:`scenario_from_map` puts
start, waypoints, goal and obstacles (:mod:`terrainnav.obstacles`) on a map;
:func:`mission_scenario` does both for the commands that take
``MAP.npz|SCENARIO.json``; :func:`order_tour` puts a scenario's waypoints in
the order asked for (``--order``) and records the choice.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

from ._io import read_json
from .errors import InvalidParameterError, InvalidScenarioError
from .points import resolve_point

#: What ``--order`` takes: the waypoints as given, the best order by expected
#: tour cost on the prior (exact; refused above the exact solver's limit), or
#: best by the 2-opt heuristic (any number of waypoints).
ORDERS = ("given", "best", "best-2opt")


def load_source(path):
    """The :class:`~terrainnav.map.Map` (a ``.npz`` archive) or the
    :class:`~terrainnav.scenario.Scenario` (JSON) in ``path``."""
    p = Path(path)
    if p.suffix.lower() == ".npz" or (p.is_file() and zipfile.is_zipfile(p)):
        from .map import load_map

        return load_map(p)
    from .scenario import Scenario

    return Scenario.load(p)


def scenario_from_map(m, start, goal, *, point_mode="rowcol", polygons=None, ovals=None, radii=None,
                      terrain_ovals=False, p=0.5, seed=0, name="", map_file=None, via=(), order="given"):
    """A :class:`~terrainnav.scenario.Scenario` on the map ``m``.

    Parameters
    ----------
    m : Map or path
        A map, or a map file (:func:`terrainnav.map.load_map`).  A scenario
        made from a file references it (``map_ref``: path and sha256 of the
        file as read), so :meth:`~terrainnav.scenario.Scenario.save` writes a
        small version 2 file; one made from a :class:`~terrainnav.map.Map`
        alone is saved as version 1 (graph and visibility inlined).
    start, goal : str or int
        Points as :func:`terrainnav.points.resolve_point` reads them (``"row,col"``,
        a corner name, ``"node:N"``...; read per ``point_mode``), or node ids.
    polygons : path or dict, optional
        GeoJSON polygons, one obstacle each (:func:`terrainnav.obstacles.polygon_obstacles`).
    ovals : int, optional
        That many ovals of ``radii`` ``(a, b)`` cells (default scaled with the grid)
        along the unblocked shortest path, or with ``via`` the shortest tour in the
        order ``order`` picks with nothing blocked (:func:`terrainnav.obstacles.path_ovals`);
        none covers a stop.
    terrain_ovals : bool
        The three ovals of the natural-terrain experiment
        (:func:`terrainnav.obstacles.terrain_ovals`, placed with ``seed``);
        those that hold no edge or touch the start, the goal or a waypoint are left out.
    p : float
        Blockage probability of each obstacle (a polygon's ``properties.p`` overrides it).
    name : str
        The scenario's name.
    map_file : path, optional
        With a :class:`~terrainnav.map.Map` ``m``: the file it was loaded
        from, to reference as a file ``m`` is (the caller vouches they hold the
        same map; it is hashed now).
    via : sequence of str or int
        Waypoints, visited in this order between start and goal: points as
        ``start`` takes them (:func:`resolve_waypoints`).
    order : {"given", "best", "best-2opt"}
        The order to visit them in (:func:`order_tour`).

    With none of the three obstacle options the scenario has no obstacles.
    A map without visibility gets incident-only visibility (said on the
    ``terrainnav`` logger), except with ``terrain_ovals``, which refuses it.
    """
    from . import obstacles as ob
    from ._scenario_map import scenario_visibility
    from .map import Map, load_map
    from .scenario import Scenario

    if (polygons is not None) + (ovals is not None) + bool(terrain_ovals) > 1:
        raise InvalidParameterError("give --obstacles or --auto-obstacles, not both")
    if isinstance(p, bool) or not (isinstance(p, (int, float)) and 0 <= p <= 1):
        raise InvalidParameterError(f"--p {p!r} must be in [0, 1]")
    ref = None
    if not isinstance(m, Map):
        ref = _map_ref(m)
        m = load_map(m)
    elif map_file is not None:
        ref = _map_ref(map_file)
    g, t = m.graph, m.terrain
    s = resolve_point(m, None, start, point_mode, name="--start")
    e = resolve_point(m, None, goal, point_mode, name="--goal")
    if s == e:
        raise InvalidScenarioError(f"--start and --goal name the same node ({s})")
    wps = resolve_waypoints(m, None, s, e, via, point_mode, order)
    vis = scenario_visibility(m, need=terrain_ovals)
    obs, meta = [], {"source": "terrainnav scenario"}
    if polygons is not None:
        data, src = polygons, "obstacles"
        if not isinstance(polygons, dict):
            data, src = read_json(polygons, "obstacles", InvalidScenarioError), str(Path(polygons))
        obs = ob.polygon_obstacles(t, g, data, p, src)
    elif ovals:
        # along the tour --order picks with nothing blocked (the obstacles' order comes after them)
        along = wps if order == "given" or not wps else order_tour(Scenario(g, vis, s, e, (), t, waypoints=wps),
                                                                   order).waypoints
        try:
            obs = ob.path_ovals(g, s, e, ovals, p, radii, via=along)
        except InvalidScenarioError as err:
            raise InvalidScenarioError(f"--auto-obstacles {ovals}: {err}") from None
    elif terrain_ovals:
        import numpy as np

        if g.node_rc is None or g.grid_shape is None:
            raise InvalidScenarioError("the map's graph has no grid, so obstacles cannot be placed automatically")
        placed = ob.terrain_ovals(t, g, s, e, radii=ob.default_oval_radii(g.grid_shape),
                                  separation=ob.default_separation(g.grid_shape),
                                  rng=np.random.default_rng(int(seed)))
        obs = ob.oval_obstacles(g, placed, p, s, e, skip_unusable=True, via=wps)
        meta = {"obstacles": "terrain ovals", "p": float(p)}
    if isinstance(m.meta.get("cost"), str):  # the unit of the costs, for route figures
        meta["cost"] = m.meta["cost"]
    return order_tour(Scenario(g, vis, s, e, tuple(obs), t, name, meta, waypoints=wps, map_ref=ref), order)


def resolve_waypoints(map_or_terrain, graph, start, goal, via, point_mode="rowcol", order="given") -> tuple:
    """The node ids of the points ``via`` (each read as :func:`terrainnav.points.resolve_point`
    reads ``--via``), checked as stops of a tour from node ``start`` to node ``goal``.

    Raises
    ------
    NodeNotFound
        A point is off the map or on a cell without data.
    InvalidScenarioError
        A waypoint names the same node as the stop before or after it; with
        ``order`` other than ``"given"``, a waypoint names the start, the goal
        or another waypoint (a best order would just skip it).
    """
    texts = list(via or ())
    nodes = [resolve_point(map_or_terrain, graph, t, point_mode, name="--via") for t in texts]
    names = ["--start", *(f"--via {t!r}" for t in texts), "--goal"]
    stops = [int(start), *nodes, int(goal)]
    if order != "given":
        for i, v in enumerate(nodes):
            same = [k for k in range(len(stops)) if stops[k] == v and k != i + 1]
            if same:
                raise InvalidScenarioError(f"--order {order}: {names[i + 1]} names the same node as "
                                           f"{names[same[0]]} (node {v}); give each stop once")
    for k in range(1, len(stops)):
        if stops[k] == stops[k - 1]:
            raise InvalidScenarioError(f"{names[k]} names the same node as {names[k - 1]} (node {stops[k]}); "
                                       f"a waypoint must differ from the stops before and after it")
    return tuple(nodes)


def order_tour(scenario, order="given"):
    """``scenario`` with its waypoints in the order ``order`` asks for (one of :data:`ORDERS`).

    ``"best"`` orders them by expected tour cost on the prior
    (:func:`terrainnav.planning.order.order_waypoints`, exact up to
    ``MAX_EXACT_WAYPOINTS``, refused above); ``"best-2opt"`` is the same up
    to that many and its 2-opt heuristic above.  The choice is recorded in
    ``meta["order"]`` (``method``, ``exact``, ``expected_cost`` of the order
    chosen, the ``worlds`` averaged and whether they were ``enumerated``, and
    the ``given`` order), so a saved scenario keeps it.  A scenario without
    waypoints, or with a recorded order and ``order="given"``, is returned as is.

    Raises
    ------
    InvalidParameterError
        ``order`` is not one of :data:`ORDERS`, or ``"best"`` is asked for
        more waypoints than the exact solver takes.
    """
    from dataclasses import replace

    if order not in ORDERS:
        raise InvalidParameterError(f"--order {order!r}: choose one of {', '.join(ORDERS)}")
    if not scenario.waypoints:
        return scenario
    if order == "given" and isinstance(scenario.meta.get("order"), dict):
        return scenario  # flown as saved: the record of how its order was chosen stays
    from .planning.order import MAX_EXACT_WAYPOINTS, order_waypoints

    method, _, heuristic = order.partition("-")
    if method == "best" and not heuristic and len(scenario.waypoints) > MAX_EXACT_WAYPOINTS:
        raise InvalidParameterError(f"--order best: {len(scenario.waypoints)} waypoints are more than the exact "
                                    f"solver takes ({MAX_EXACT_WAYPOINTS}); use --order best-2opt for a heuristic "
                                    f"order, or --order given")
    chosen = order_waypoints(scenario, method, heuristic=heuristic or None)
    cost = float(chosen.expected_cost)
    meta = {**scenario.meta, "order": {"method": order, "exact": bool(chosen.exact),
                                       "expected_cost": cost if math.isfinite(cost) else None,
                                       "worlds": int(chosen.worlds), "enumerated": bool(chosen.enumerated),
                                       "given": list(scenario.waypoints)}}
    out = scenario.with_waypoints(chosen.order) if tuple(chosen.order) != scenario.waypoints else scenario
    return replace(out, meta=meta)


def _map_ref(path):
    """The :class:`~terrainnav.scenario.MapRef` of the map file ``path`` (None when it
    cannot be read: :func:`~terrainnav.map.load_map` then says why)."""
    from .scenario import MapRef

    p = Path(path)
    try:
        if not p.is_file():
            return None
        return MapRef.of(p)
    except OSError:
        return None


def mission_scenario(source, *, start=None, goal=None, point_mode="rowcol", polygons=None, ovals=None,
                     radii=None, terrain_ovals=False, p=0.5, seed=0, name=None, scenario_points=True,
                     default_points=None, via=None, order="given"):
    """The scenario a command runs on, from ``MAP.npz|SCENARIO.json`` and its options.

    ``source`` is a path, a :class:`~terrainnav.map.Map` or a
    :class:`~terrainnav.scenario.Scenario`.  On a map, the scenario is
    :func:`scenario_from_map` with the other arguments (``name`` defaults to
    the file's stem); ``start`` and ``goal`` are needed unless
    ``default_points`` gives them.  A scenario brings its own obstacles, so
    obstacle options are refused; ``start`` / ``goal`` replace its own when
    ``scenario_points`` allows it, else they are refused too.  ``via``
    (waypoints, see :func:`scenario_from_map`) replaces a scenario's own
    waypoints the same way; ``order`` (:func:`order_tour`) orders whichever
    waypoints the scenario ends up with.
    """
    from dataclasses import replace

    from .map import Map
    from .scenario import Scenario

    src = source if isinstance(source, (Map, Scenario)) else load_source(source)
    where = "" if isinstance(source, (Map, Scenario)) else f"{source}: "
    if isinstance(src, Map):
        if default_points is not None:
            start = default_points[0] if start is None else start
            goal = default_points[1] if goal is None else goal
        if start is None or goal is None:
            raise InvalidParameterError(f"{where}a map needs --start and --goal")
        if name is None:
            name = Path(source).stem if where else ""
        return scenario_from_map(src, start, goal, point_mode=point_mode, polygons=polygons, ovals=ovals,
                                 radii=radii, terrain_ovals=terrain_ovals, p=p, seed=seed, name=name,
                                 via=via or (), order=order)
    if polygons is not None or ovals is not None:
        raise InvalidParameterError(f"{where}a scenario brings its own obstacles; "
                                    f"--obstacles/--auto-obstacles apply to a MAP.npz")
    if start is None and goal is None and not via:
        return order_tour(src, order)
    if not scenario_points:
        raise InvalidParameterError(f"{where}a scenario has its own start, goal and waypoints; "
                                    f"--start/--goal/--via apply to a MAP.npz")
    s = src.start if start is None else resolve_point(src.terrain, src.graph, start, point_mode, name="--start")
    e = src.goal if goal is None else resolve_point(src.terrain, src.graph, goal, point_mode, name="--goal")
    if s == e:
        raise InvalidScenarioError(f"--start and --goal name the same node ({s})")
    if via:
        wps = resolve_waypoints(src.terrain, src.graph, s, e, via, point_mode, order)
    else:
        wps = src.waypoints
        resolve_waypoints(src.terrain, src.graph, s, e, [f"node:{w}" for w in wps], "rowcol", order)
    meta = {k: v for k, v in src.meta.items() if k != "order"}
    return order_tour(replace(src, start=s, goal=e, waypoints=wps, meta=meta), order)


def tour_line(scenario) -> str:
    """One line saying a scenario's waypoints in visiting order and how that order was chosen
    ('' without waypoints): what ``scenario`` and ``plan`` print."""
    if not scenario.waypoints:
        return ""
    rc = scenario.graph.node_rc

    def where(v):
        return f"node {v}" if rc is None else f"({rc[v, 0]},{rc[v, 1]})"

    text = "waypoints in visiting order: " + ", ".join(f"W{i + 1} {where(v)}" for i, v in enumerate(scenario.waypoints))
    o = scenario.meta.get("order") if isinstance(scenario.meta, dict) else None
    if isinstance(o, dict):
        how = {"given": "as given", "best": "best", "best-2opt": "best by 2-opt"}.get(o.get("method"), o.get("method"))
        if o.get("method") != "given":
            how += " (exact)" if o.get("exact") else " (heuristic)"
        text += f"; order {how}"
        if o.get("expected_cost") is not None:
            from .costs import cost_unit
            from .route_stats import format_cost, scenario_cost_model

            unit = cost_unit(scenario_cost_model(scenario))
            text += f", expected tour cost {format_cost(o['expected_cost'], unit)} on the prior"
        given = [int(v) for v in o.get("given") or ()]
        if given and tuple(given) != scenario.waypoints:
            text += "; --via order was " + ", ".join(where(v) for v in given)
    return text
