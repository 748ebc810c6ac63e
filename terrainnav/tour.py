"""Tours: the stops of a scenario visited in order, as shortest paths and as an agent intends them.

A scenario's *stops* are ``(start, *waypoints, goal)``; a tour walks one leg
from each stop to the next.

- :func:`shortest_tour` / :func:`tour_cost`: the least-cost tour through the
  stops in their order on a (masked) graph, the sum of the legs' shortest
  paths (``Mission.true_cost`` on the true graph);
- :func:`plan_tour`: the tour an agent intends before any observation, each
  leg planned from the previous stop on the full map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._validation import check_generator
from .errors import GoalUnreachable
from .planning.base import Agent, Knowledge
from .planning.sampling import shortest_path


def shortest_tour(graph, stops, *, open_mask=None):
    """The least-cost walk through ``stops`` in order using only edges with ``open_mask`` True.

    Returns ``(legs, cost)``: the shortest path of every leg (``None`` for a
    leg whose stops are not connected) and the tour's cost (``inf`` when a leg
    is not connected).

    >>> from terrainnav.graph import Graph
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 2.0])
    >>> legs, cost = shortest_tour(g, [0, 2, 1])
    >>> [p.tolist() for p in legs], cost
    ([[0, 1, 2], [2, 1]], 5.0)
    """
    stops = [int(v) for v in stops]
    legs, total = [], 0.0
    for a, b in zip(stops[:-1], stops[1:]):
        path, c = shortest_path(graph, a, b, open_mask=open_mask)
        legs.append(path)
        total += c
    return legs, float(total)


def tour_cost(graph, stops, *, open_mask=None):
    """``(cost, connected)`` of :func:`shortest_tour`: the tour's least cost and whether every leg is connected."""
    legs, cost = shortest_tour(graph, stops, open_mask=open_mask)
    return cost, all(p is not None for p in legs)


def join_legs(legs) -> np.ndarray:
    """One node path from per-leg paths (each starting where the previous one ended)."""
    parts = [np.asarray(p, dtype=np.int64) for p in legs]
    if not parts:
        return np.empty(0, dtype=np.int64)
    return np.concatenate([parts[0], *(p[1:] for p in parts[1:])])


@dataclass
class TourPlan:
    """The tour an agent intends before any observation.

    ``legs`` holds the agent's first :class:`~terrainnav.planning.base.Plan`
    of every leg, ``path`` the legs joined (each waypoint once), ``cost`` the
    sum of the legs' costs on the map, ``utilities`` the edge utility the
    agent planned each leg with (a copy; None for an agent without one).
    """

    legs: list
    path: np.ndarray
    cost: float
    utilities: list = field(default_factory=list)


def plan_tour(scenario, agent: Agent, rng: np.random.Generator) -> TourPlan:
    """What ``agent`` intends to walk on ``scenario`` before it has observed anything.

    ``agent.begin(scenario, rng)``, then one plan per leg on the full map with
    nothing observed, each from the previous stop (``agent.begin_leg`` before
    every leg after the first), as :func:`~terrainnav.mission.run_mission`
    would plan if nothing were ever seen.  An agent whose plan stops short of
    its leg's target (RPP's walk to a vantage point) has that plan recorded;
    the next leg still starts at the stop.  Raises
    :class:`~terrainnav.errors.GoalUnreachable` when a leg cannot be planned.

    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario
    >>> from terrainnav.planning.agents import ShortestPathAgent
    >>> g = Graph.from_edges(4, [[0, 1], [1, 2], [2, 3]], [1.0, 1.0, 1.0])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, waypoints=(2, 1))
    >>> t = plan_tour(s, ShortestPathAgent(), np.random.default_rng(0))
    >>> t.path.tolist(), t.cost, len(t.legs)
    ([0, 1, 2, 1, 2, 3], 5.0, 3)
    """
    check_generator(rng)
    g = scenario.graph
    stops = scenario.stops
    open_mask = np.ones(g.n_edges, dtype=bool)
    observed = np.zeros(g.n_edges, dtype=bool)
    agent.begin(scenario, rng)
    plans, utilities = [], []
    for leg in range(len(stops) - 1):
        know = Knowledge(scenario, stops[leg], open_mask, observed, 0, [stops[leg]], goal=stops[leg + 1], leg=leg)
        if leg:
            agent.begin_leg(know)
        plan = agent.plan(know)
        if plan is None:
            what = "the goal" if leg == len(stops) - 2 else f"waypoint {leg + 1} (node {stops[leg + 1]})"
            raise GoalUnreachable(f"{what} cannot be reached from node {stops[leg]} on the map")
        plans.append(plan)
        u = getattr(agent, "utility", None)
        utilities.append(None if u is None else np.array(u, dtype=np.float64))
    return TourPlan(plans, join_legs([p.path for p in plans]), float(sum(p.cost for p in plans)), utilities)
