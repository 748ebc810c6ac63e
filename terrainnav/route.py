"""One route, planned and optionally flown: the job of ``terrainnav plan``.

:func:`plan_route` takes a scenario (or a map with start, goal and obstacles,
see :func:`terrainnav.sources.mission_scenario`), builds the reward agent,
plans from the start (``argmax lam * R_obs - cost`` over a sampled tree),
optionally flies the mission on a realisation drawn with ``truth_seed``, and
writes the preview and route exports asked for.  The result carries a
JSON-ready report; :func:`format_route` is its text.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import GoalUnreachable, InvalidParameterError
from .progress import phase

#: How many vantage points of the intended route are reported.
TOP_VANTAGE = 10


@dataclass(frozen=True)
class Route:
    """What :func:`plan_route` made.

    ``report`` is JSON-ready: ``agent``, ``start``, ``goal``, ``route`` (nodes
    with row and col), ``cost``, ``obs_reward``, ``reward``, ``shortest_cost``,
    ``detour``, ``candidates``, ``vantage_points`` (nodes of the route whose
    view adds utility from edges they do not touch, with ``step`` and
    ``gain``), ``obstacles``, ``mission`` (None, or the flown mission's
    blocked obstacles, outcome, cost, replans, steps, planning time, vantage
    points visited and path), then ``lambda_auto`` with ``lam="auto"`` and
    ``outputs`` when files were written.  On a tour, ``route`` is the
    intended tour (legs joined), ``cost``, ``obs_reward``, ``reward`` and
    ``candidates`` are summed over its legs, ``shortest_cost`` is the
    unblocked shortest tour, ``vantage_points`` prices each leg's view by the
    utility that leg was planned with (each with its ``leg``; an edge seen on
    an earlier leg adds nothing) and ``order``, ``waypoints`` and ``legs``
    (:func:`terrainnav.route_tour.tour_report`) follow the figures.

    The route in figures (:mod:`terrainnav.route_stats`): ``intended`` and
    ``walked`` (node ids; ``walked`` None unless flown) and ``walked_rc``;
    ``figures`` with the ``intended`` and ``walked`` routes' figures; at the
    top level the figures of the route exported (walked if flown, else
    intended): ``length_m``, ``length_3d_m``, ``ascent_m``, ``descent_m``,
    ``max_slope_deg``, ``time_s``, ``cost_model``, ``cost_unit``; then
    ``replans``, ``plan_ms``, ``status`` (``"planned"`` unless flown) and
    ``vantage`` (the vantage points ``V1``, ``V2``... of the preview and the
    exports, in walking order).  ``cost`` is the cost of that same route
    (the mission's realised cost when flown) and ``plan_cost`` the intended
    route's.
    """

    scenario: object
    lam: float
    plan: object
    mission: object = None
    tuning: object = None
    note: str | None = None
    outputs: tuple = ()
    report: dict = field(default_factory=dict)


def _where(graph, v):
    if graph.node_rc is None:
        return {"node": int(v)}
    return {"node": int(v), "row": int(graph.node_rc[v, 0]), "col": int(graph.node_rc[v, 1])}


def plan_route(source, *, lam=3.0, truth_seed=None, seed=0, agent_options=None, preview=None, geojson=None,
               gpx=None, kml=None, progress=False, **scenario_options) -> Route:
    """Plan (and with ``truth_seed`` fly) the reward agent's route on ``source``.

    Parameters
    ----------
    source : path, Map or Scenario
        With ``scenario_options`` (``start``, ``goal``, ``point_mode``,
        ``polygons``, ``ovals``, ``radii``, ``p``) as
        :func:`terrainnav.sources.mission_scenario` takes them.
    lam : float or "auto"
        Weight of the observation reward; ``"auto"`` tunes it first
        (:func:`terrainnav.tuning.auto_lambda`) on the obstacles and their p.
    truth_seed : int, optional
        Draw the true blockages with this seed and fly the mission (needs obstacles).
    seed : int
        Seed of the agent's tree sampling.
    agent_options : dict, optional
        Keywords of :class:`~terrainnav.planning.agents.RewardAgent` (``n``,
        ``r``, ``m``, ``preset``, ``max_paths``).
    preview, geojson, gpx, kml : path, optional
        Files to write (:func:`terrainnav.route_files.write_route_outputs`);
        their paths are checked before any planning.
    progress : bool
        Phase lines on stderr for steps that take more than a few seconds.

    Raises
    ------
    GoalUnreachable
        The goal cannot be reached from the start even with nothing blocked.
    """
    from .mission import run_mission
    from .planning.agents import RewardAgent
    from .planning.base import Knowledge
    from .route_files import check_route_outputs, write_route_outputs
    from .sources import mission_scenario

    scenario = mission_scenario(source, **scenario_options)
    outputs = dict(preview=preview, geojson=geojson, gpx=gpx, kml=kml)
    if any(v is not None for v in outputs.values()):
        check_route_outputs(scenario, **outputs)
    agent_options = dict(agent_options or {})
    tuned = note = None
    if lam == "auto":
        from .tuning import auto_lambda

        lam, tuned, note = auto_lambda(scenario, seed=seed, agent_options=agent_options)
    g = scenario.graph
    agent = RewardAgent(lam, **agent_options)
    if truth_seed is not None and scenario.n_obstacles == 0:
        raise InvalidParameterError("--truth-seed needs obstacles (--obstacles, --auto-obstacles or a scenario)")
    sp_legs = _shortest_legs(scenario)
    sp_cost = float(sum(sp_legs))
    t0 = time.perf_counter()
    tour = None
    with phase("sampling path trees and choosing the route", progress):
        if scenario.waypoints:
            tour, plan = _plan_tour(scenario, agent, seed)
        else:
            agent.begin(scenario, np.random.default_rng(seed))
            k = Knowledge(scenario, scenario.start, np.ones(g.n_edges, bool), np.zeros(g.n_edges, bool), 0,
                          [scenario.start])
            plan = agent.plan(k)
        plan_ms = (time.perf_counter() - t0) * 1e3
        report = _report(scenario, agent, plan, sp_cost, tour)
    mission = None
    if truth_seed is not None:
        real = scenario.draw_realization(np.random.default_rng(truth_seed))
        with phase("flying the mission (observing, replanning)", progress):
            mission = run_mission(scenario, real, RewardAgent(lam, **agent_options), np.random.default_rng(seed))
        report["mission"] = {
            "blocked_obstacles": list(real), "reached": mission.reached, "status": mission.status,
            "cost": mission.cost, "true_shortest_cost": mission.true_cost, "replans": mission.replans,
            "steps": mission.steps, "plan_ms": round(mission.plan_ms, 3),
            "vantage_points": [_where(g, v) for v in mission.vantage_points],
            "path": [_where(g, v) for v in mission.path.tolist()],
        }
    report.update(_figures(scenario, plan, mission, plan_ms))
    if scenario.waypoints:
        from .route_tour import tour_report

        report.update(tour_report(scenario, plan, tour, mission, sp_legs))
    if tuned is not None:
        d = tuned.to_dict()
        report["lambda_auto"] = {"chosen_lambda": lam, "reason": tuned.reason, "message": note,
                                 "candidates": d["candidates"], "sp": d["sp"]}
    written = ()
    if any(v is not None for v in outputs.values()):
        written = tuple(write_route_outputs(scenario, plan, mission, lam, **outputs))
        report["outputs"] = [str(w) for w in written]
    return Route(scenario, lam, plan, mission, tuned, note, written, report)


def _shortest_legs(scenario) -> list:
    """The unblocked shortest cost of each leg (one leg without waypoints); GoalUnreachable names a stop cut off."""
    from .legs import stop_names
    from .planning.sampling import shortest_path

    stops = (scenario.start, *scenario.waypoints, scenario.goal)
    if not scenario.waypoints:
        path, cost = shortest_path(scenario.graph, scenario.start, scenario.goal)
        if path is None:
            raise GoalUnreachable(f"goal node {scenario.goal} cannot be reached from start node {scenario.start} "
                                  f"on this map")
        return [cost]
    names = stop_names(len(scenario.waypoints))
    out = []
    for k, (a, b) in enumerate(zip(stops, stops[1:])):
        path, cost = shortest_path(scenario.graph, a, b)
        if path is None:
            raise GoalUnreachable(f"{names[k + 1]} (node {b}) cannot be reached from {names[k]} (node {a}) "
                                  f"on this map, even with nothing blocked")
        out.append(cost)
    return out


def _plan_tour(scenario, agent, seed):
    """The intended tour (:func:`terrainnav.tour.plan_tour`) and one Plan of it all: path, cost,
    observation reward and reward summed over the legs."""
    from .planning.base import Plan
    from .tour import plan_tour

    tour = plan_tour(scenario, agent, np.random.default_rng(seed))
    legs = list(tour.legs)
    obs = float(sum(leg.obs_reward for leg in legs))
    reward = float(sum(leg.reward for leg in legs))
    cands = [leg.info.get("candidates") for leg in legs]
    info = {"candidates": None if any(c is None for c in cands) else int(sum(cands)), "legs": len(legs)}
    return tour, Plan(np.asarray(tour.path, dtype=np.int64), float(tour.cost), obs, reward, info)


def _tour_gains(scenario, tour) -> list:
    """The observation gains of a tour, leg by leg: each leg's view priced by the utility it was planned with.

    An edge seen on an earlier leg adds nothing later; the best ``TOP_VANTAGE``
    over the tour, each with its ``leg`` and its ``step`` on the joined tour.
    """
    from .vantage import route_gains

    g = scenario.graph
    seen = np.zeros(g.n_edges, dtype=bool)
    out, step0 = [], 0
    for i, (leg, u) in enumerate(zip(tour.legs, tour.utilities)):
        path = np.asarray(leg.path, dtype=np.int64)
        if u is not None:
            out += [{**d, "leg": i} for d in route_gains(g, scenario.visibility, path, u, TOP_VANTAGE, seen, step0)]
        step0 += max(0, len(path) - 1)
    out.sort(key=lambda d: (-d["gain"], d["step"]))
    return out[:TOP_VANTAGE]


def _report(scenario, agent, plan, sp_cost, tour=None) -> dict:
    from .vantage import route_gains

    g = scenario.graph
    return {
        "agent": agent.name,
        "start": _where(g, scenario.start),
        "goal": _where(g, scenario.goal),
        "route": [_where(g, v) for v in plan.path.tolist()],
        "cost": plan.cost,
        "obs_reward": plan.obs_reward,
        "reward": plan.reward,
        "shortest_cost": sp_cost,
        "detour": plan.cost - sp_cost,
        "candidates": plan.info.get("candidates"),
        # a tour's utility changes from leg to leg: each leg is priced by its own
        "vantage_points": (_tour_gains(scenario, tour) if tour is not None else
                           route_gains(g, scenario.visibility, plan.path, agent.utility, TOP_VANTAGE)),
        "obstacles": scenario.n_obstacles,
        "mission": None,
    }


def _figures(scenario, plan, mission, plan_ms) -> dict:
    """The route-figure keys of the report (see :class:`Route`)."""
    from .route_files import route_vantage
    from .costs import cost_unit
    from .route_stats import FIGURES, route_figures, scenario_cost_model

    g, t = scenario.graph, scenario.terrain
    model = scenario_cost_model(scenario)
    measurable = t is not None and g.node_rc is not None and tuple(g.grid_shape or t.shape) == tuple(t.shape)

    def fig(path):
        return route_figures(t, g, path, cost_model=model).to_dict() if measurable else None

    walked = None if mission is None else mission.path
    figs = {"intended": fig(plan.path), "walked": None if walked is None else fig(walked)}
    shown = figs["walked"] if walked is not None else figs["intended"]
    out = {"intended": plan.path.tolist(), "walked": None if walked is None else walked.tolist(),
           "walked_rc": None if walked is None or g.node_rc is None else g.node_rc[walked].tolist(),
           "figures": figs}
    out["plan_cost"] = plan.cost
    out["cost"] = plan.cost if mission is None else mission.cost
    for key in FIGURES:
        if key not in ("cost", "steps"):
            out[key] = None if shown is None else shown[key]
    if shown is None:
        out["cost_model"], out["cost_unit"] = model, cost_unit(model)
    out["replans"] = 0 if mission is None else mission.replans
    out["plan_ms"] = round(plan_ms if mission is None else mission.plan_ms, 3)
    out["status"] = "planned" if mission is None else str(mission.status)
    out["vantage"] = [{"name": f"V{i + 1}", **_where(g, v), "step": int(step), "edges_revealed": int(len(e))}
                      for i, (step, v, e) in enumerate(route_vantage(scenario, plan, mission))]
    return out


def _fmt_node(d):
    return f"({d['row']},{d['col']})" if "row" in d else f"node {d['node']}"


def _fmt_figures(f, cost=None) -> str:
    from .route_stats import RouteFigures

    if f is None:
        return "" if cost is None else f"cost {cost:.4f}"
    return RouteFigures(**{**f, "cost": f["cost"] if cost is None else cost}).summary()


def format_route(rep: dict, verbose: bool = False) -> str:
    """The text of a :class:`Route` report (what ``terrainnav plan`` prints).

    A summary: on a tour, its stops in visiting order with how the order was
    chosen and each leg's cost; the intended route's figures (length, climb,
    steepest step, Tobler time, cost), its reward, its vantage points
    numbered as in the preview, and the mission's outcome and walked route
    when flown.
    ``verbose`` adds every node of the routes and the observation gains.
    """
    from .costs import cost_unit
    from .route_stats import format_cost

    unit = rep.get("cost_unit") or cost_unit(rep.get("cost_model"))
    figs = rep.get("figures") or {}
    from .route_tour import format_tour

    lines = [f"agent {rep['agent']}: start {_fmt_node(rep['start'])} -> goal {_fmt_node(rep['goal'])}"]
    lines += format_tour(rep, unit)
    plan_cost = rep.get("plan_cost", rep["cost"])
    lines.append(f"intended route ({len(rep['route'])} nodes): {_fmt_figures(figs.get('intended'), plan_cost)}")
    if verbose:
        lines.append("  nodes: " + " ".join(_fmt_node(d) for d in rep["route"]))
    lines.append(f"shortest {'tour' if rep.get('waypoints') else 'path'} {format_cost(rep['shortest_cost'], unit)}, detour "
                 f"{'+' if rep['detour'] >= 0 else '-'}{format_cost(abs(rep['detour']), unit)}; observation reward "
                 f"{rep['obs_reward']:.4f}, reward {rep['reward']:.4f} ({rep['candidates']} candidate paths)")
    vps = rep.get("vantage") or []
    where = "walked" if rep["mission"] is not None else "intended"
    if vps:
        lines.append(f"vantage points on the {where} route (as in the preview): " + "; ".join(
            f"{d['name']} {_fmt_node(d)} step {d['step']}, {d['edges_revealed']} edges seen first" for d in vps))
    else:
        lines.append(f"vantage points on the {where} route: none")
    if verbose and rep["vantage_points"]:
        vp = ", ".join(f"{_fmt_node(d)} step {d['step']}{' (leg %d)' % (d['leg'] + 1) if 'leg' in d else ''} "
                       f"gain {d['gain']:.3f}" for d in rep["vantage_points"])
        lines.append(f"observation gains on the intended route: {vp}")
    m = rep["mission"]
    if m is not None:
        lines.append(f"mission: blocked obstacles {m['blocked_obstacles'] or 'none'}; "
                     f"{'reached the goal' if m['reached'] else 'did not reach the goal (' + m['status'] + ')'}; "
                     f"realised cost {format_cost(m['cost'], unit)} (true shortest "
                     f"{format_cost(m['true_shortest_cost'], unit)}), {m['replans']} replans, {m['steps']} steps, "
                     f"{m['plan_ms']:.1f} ms planning")
        lines.append(f"walked route ({len(m['path'])} nodes): {_fmt_figures(figs.get('walked'), m['cost'])}")
        if verbose:
            lines.append("  nodes: " + " ".join(_fmt_node(d) for d in m["path"]))
    return "\n".join(lines)
