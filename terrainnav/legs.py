"""The legs of a tour: where a route passes each waypoint, and its pieces between stops.

A tour visits ``start``, waypoints ``W1``, ``W2``... in order, then ``goal``;
leg ``k`` (numbered from 1) runs from stop ``k - 1`` to stop ``k``.  A route
(walked or intended, node ids in walking order) is split at the steps where
it reaches each waypoint; consecutive legs share that step's node.  A
waypoint counts as reached only once the one before it has been (passing
``W2`` on the way to ``W1`` does not count), as a mission counts it.

These functions read node ids and steps only, so the exports, the previews
and the reports split a route the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidParameterError


def stop_names(n_waypoints: int) -> tuple:
    """``("Start", "W1", ..., "Goal")`` for a tour through ``n_waypoints`` waypoints.

    >>> stop_names(2)
    ('Start', 'W1', 'W2', 'Goal')
    """
    return ("Start", *(f"W{i + 1}" for i in range(int(n_waypoints))), "Goal")


def waypoint_steps(route, waypoints) -> tuple:
    """The steps (indices into ``route``) at which it reaches each waypoint, in order.

    Waypoint ``k`` is looked for only after the step at which waypoint
    ``k - 1`` was reached; the result is shorter than ``waypoints`` when the
    route ends before reaching them all.

    >>> waypoint_steps([0, 1, 2, 1, 3, 4], [2, 1, 4])
    (2, 3, 5)
    >>> waypoint_steps([0, 1, 2], [2, 7])
    (2,)
    """
    route = np.asarray(route, dtype=np.int64).ravel()
    out, at = [], 0
    for w in waypoints:
        hit = np.flatnonzero(route[at:] == int(w))
        if not len(hit):
            break
        at += int(hit[0])
        out.append(at)
    return tuple(out)


@dataclass(frozen=True)
class Leg:
    """One leg of a route: ``number`` (from 1), the names of the stops it joins
    (``origin``, ``target``), the steps of the route it spans (``first_step``
    to ``last_step``, both included) and whether it reached its target
    (``complete``; False for the leg a mission ended on before its stop)."""

    number: int
    origin: str
    target: str
    first_step: int
    last_step: int
    complete: bool

    def nodes(self, route) -> np.ndarray:
        """The leg's nodes of ``route`` (its first and last included)."""
        return np.asarray(route, dtype=np.int64)[self.first_step:self.last_step + 1]

    def to_dict(self) -> dict:
        return {"leg": self.number, "from": self.origin, "to": self.target, "first_step": self.first_step,
                "last_step": self.last_step, "complete": self.complete}


def route_legs(route, waypoints, goal, steps=None) -> list:
    """The :class:`Leg` pieces of ``route`` for a tour through ``waypoints`` to ``goal``.

    ``steps`` are the steps at which each waypoint was reached (a mission's
    ``waypoint_steps``); by default :func:`waypoint_steps` of the route.  The
    legs cover the route from its first node to its last: one per waypoint
    reached, plus the leg on which the route ends (complete when it ends on
    ``goal`` with every waypoint reached).  Without waypoints there is one leg,
    ``Start`` to ``Goal``.

    >>> [(leg.target, leg.first_step, leg.last_step, leg.complete) for leg in route_legs([0, 1, 2, 3], [1], 3)]
    [('W1', 0, 1, True), ('Goal', 1, 3, True)]
    >>> [(leg.target, leg.complete) for leg in route_legs([0, 1, 2, 4], [2, 5], 3)]
    [('W1', True), ('W2', False)]
    """
    route = np.asarray(route, dtype=np.int64).ravel()
    if not len(route):
        raise InvalidParameterError("a route needs at least one node")
    waypoints = tuple(int(w) for w in waypoints)
    steps = waypoint_steps(route, waypoints) if steps is None else tuple(int(s) for s in steps)
    if len(steps) > len(waypoints):
        raise InvalidParameterError(f"{len(steps)} waypoint steps for {len(waypoints)} waypoints")
    last = len(route) - 1
    prev = 0
    for k, s in enumerate(steps):
        if not prev <= s <= last or int(route[s]) != waypoints[k]:
            raise InvalidParameterError(f"waypoint step {s} is not where the route reaches waypoint {k + 1} "
                                        f"(node {waypoints[k]}) after step {prev}")
        prev = s
    names = stop_names(len(waypoints))
    legs, first = [], 0
    for k, s in enumerate(steps):
        legs.append(Leg(k + 1, names[k], names[k + 1], first, s, True))
        first = s
    k = len(steps)
    done = k == len(waypoints) and int(route[-1]) == int(goal)
    if first < last or not legs or done:
        legs.append(Leg(k + 1, names[k], names[k + 1], first, last, done))
    return legs
