"""The tour part of ``terrainnav plan``'s report: waypoints, the order chosen and the legs.

:func:`tour_report` adds to a :class:`~terrainnav.route.Route` report of a
scenario with waypoints; :func:`format_tour` is its text.  Legs are split
as :mod:`terrainnav.legs` splits them, so the report, the preview and the
exports number the same legs.
"""

from __future__ import annotations

import math

import numpy as np


def _where(graph, v):
    if graph.node_rc is None:
        return {"node": int(v)}
    return {"node": int(v), "row": int(graph.node_rc[v, 0]), "col": int(graph.node_rc[v, 1])}


def _number(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


def tour_report(scenario, plan, tour, mission, shortest_legs) -> dict:
    """The report keys of a tour (see :func:`terrainnav.route.plan_route`).

    ``order``: how the waypoints' order was chosen (``method``, ``exact``,
    ``expected_cost``, ``given``: the scenario's ``meta["order"]``; ``given``
    alone when nothing was recorded).  ``waypoints``: per waypoint ``name``
    (``W1``...), node (row, col), ``planned_step`` (where the intended tour
    reaches it), ``step`` (where the walked tour reached it; the planned step
    when not flown; None when the mission ended first) and ``reached``.
    ``legs``: per leg ``leg``, ``from``, ``to``, ``shortest_cost`` (unblocked),
    ``plan_cost`` and ``plan_steps`` (the intended leg), ``cost`` and
    ``steps`` (the walked leg; the intended one when not flown; None for a
    leg never started), ``first_step`` / ``last_step`` on the route exported,
    ``complete``, and the leg's ``length_m``, ``ascent_m``, ``descent_m`` and
    ``time_s`` on a measurable map.
    """
    from .legs import route_legs, stop_names
    from .route_stats import route_figures, scenario_cost_model

    g, t = scenario.graph, scenario.terrain
    wps = tuple(int(w) for w in (getattr(mission, "waypoints", None) or scenario.waypoints))
    names = stop_names(len(wps))
    plan_legs = list(tour.legs) if tour is not None else []
    planned = np.cumsum([len(leg.path) - 1 for leg in plan_legs]).tolist() if plan_legs else []
    intended = route_legs(plan.path, wps, scenario.goal, planned[:len(wps)] if plan_legs else None)
    if mission is not None:
        shown = route_legs(mission.path, wps, scenario.goal, getattr(mission, "waypoint_steps", None))
        route = mission.path
    else:
        shown, route = intended, plan.path
    model = scenario_cost_model(scenario)
    measurable = t is not None and g.node_rc is not None and tuple(g.grid_shape or t.shape) == tuple(t.shape)
    reached = {leg.number - 1: leg.last_step for leg in shown if leg.complete}
    order = scenario.meta.get("order") if isinstance(scenario.meta, dict) else None
    out = {"order": dict(order) if isinstance(order, dict) else {"method": "given", "given": list(wps)}}
    out["waypoints"] = [
        {"name": names[i + 1], **_where(g, w),
         "planned_step": int(planned[i]) if i < len(planned) else None,
         "step": reached.get(i), "reached": (i in reached) if mission is not None else None}
        for i, w in enumerate(wps)]
    legs = []
    for k in range(len(wps) + 1):
        leg = {"leg": k + 1, "from": names[k], "to": names[k + 1], "shortest_cost": _number(shortest_legs[k]),
               "plan_cost": _number(plan_legs[k].cost) if k < len(plan_legs) else None,
               "plan_steps": int(len(plan_legs[k].path) - 1) if k < len(plan_legs) else None,
               "cost": None, "steps": None, "first_step": None, "last_step": None, "complete": False}
        if k < len(shown):
            s = shown[k]
            nodes = s.nodes(route)
            leg.update(cost=float(g.path_cost(nodes)) if len(nodes) > 1 else 0.0, steps=int(len(nodes) - 1),
                       first_step=s.first_step, last_step=s.last_step, complete=s.complete)
            if measurable and len(nodes) > 1:
                f = route_figures(t, g, nodes, cost_model=model)
                leg.update(length_m=round(f.length_m, 1), ascent_m=round(f.ascent_m, 1),
                           descent_m=round(f.descent_m, 1), time_s=round(f.time_s, 1))
        legs.append(leg)
    out["legs"] = legs
    return out


def format_tour(rep: dict, unit: str) -> list:
    """Text lines of a report's tour keys ([] without waypoints)."""
    from .route_stats import format_cost, format_length

    wps = rep.get("waypoints") or []
    if not wps:
        return []

    def node(d):
        return f"({d['row']},{d['col']})" if "row" in d else f"node {d['node']}"

    o = rep.get("order") or {}
    how = {"given": "as given", "best": "best (least expected cost on the prior)",
           "best-2opt": "best by 2-opt (least expected cost on the prior, heuristic)"}.get(o.get("method"), "given")
    if o.get("method") == "best" and o.get("exact") is not None:
        how += ", exact" if o.get("exact") else ", heuristic"
    line = f"tour: Start {node(rep['start'])} -> " + " -> ".join(f"{d['name']} {node(d)}" for d in wps) \
        + f" -> Goal {node(rep['goal'])}; order {how}"
    if o.get("expected_cost") is not None:
        line += f", expected cost {format_cost(o['expected_cost'], unit)}"
    lines = [line]
    flown = rep.get("mission") is not None
    parts = []
    for leg in rep.get("legs") or []:
        text = f"{leg['leg']} {leg['from']}->{leg['to']}"
        if leg["cost"] is None:
            parts.append(text + " not started")
            continue
        text += f" {format_cost(leg['cost'], unit)}"
        if leg.get("length_m") is not None:
            text += f" ({format_length(leg['length_m'])})"
        if flown and leg["plan_cost"] is not None:
            text += f", planned {format_cost(leg['plan_cost'], unit)}"
        text += f", shortest {format_cost(leg['shortest_cost'], unit)}"
        if flown:
            text += f", {leg['to']} reached at step {leg['last_step']}" if leg["complete"] else \
                f", {leg['to']} not reached"
        parts.append(text)
    lines.append(f"legs ({'walked' if flown else 'intended'}): " + "; ".join(parts))
    return lines
