"""One mission: an agent walks from start through its waypoints to goal on one realisation of the blockages.

:func:`run_mission` owns the loop of Algorithm 1 for every agent:

1. ``agent.begin(scenario, rng)``, then ``agent.plan`` from the start (before
   any observation);
2. at each node the agent stands on (start included) it observes ``vis(node)``
   (incident edges always); newly seen blocked edges leave the known graph;
3. it replans when ``agent.needs_replan`` says so, or when its plan ends
   before the leg's target (RPP's walk to a vantage point); at a waypoint it
   calls ``agent.begin_leg`` and plans the next leg;
4. it steps to the next node of its plan.

With waypoints the mission is a tour of legs, start to the first waypoint,
waypoint to waypoint, the last waypoint to the goal, flown with one memory
(see :func:`run_mission`).  The mission ends at the goal (``reached=True``),
when the known graph no longer connects the agent to the goal
(``status="cut-off"``) or to the next waypoint (``"waypoint-cut-off"``), or
after ``max_steps`` steps (``status="step-limit"``, a guard against a looping
agent); :class:`MissionStatus` names the four.  A step over an edge that is blocked, or not known to be open,
raises ``RuntimeError``: no agent may ever do that.

Vantage points visited (``Mission.vantage_points``): the walked nodes at which
the agent observed, for the first time, an *uncertain* edge (one of an
obstacle with ``p > 0``) that is not incident to that node — places where
remote sight, not contact, revealed something the blockages could hide.
The definition does not depend on the agent, so agents can be compared.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ._validation import check_generator
from .errors import InvalidParameterError
from .planning.base import Agent, Knowledge
from .tour import tour_cost


class MissionStatus(StrEnum):
    """How a mission ended; each member is its string (``"reached"``, ...) in CSV and JSON output.

    >>> MissionStatus.CUT_OFF == "cut-off", f"{MissionStatus.STEP_LIMIT}"
    (True, 'step-limit')
    """

    REACHED = "reached"
    CUT_OFF = "cut-off"
    STEP_LIMIT = "step-limit"
    WAYPOINT_CUT_OFF = "waypoint-cut-off"


@dataclass
class Mission:
    """The record of one mission.

    Attributes
    ----------
    agent : str
        The agent's name (``sp``, ``lambda=3``, ``rpp``).
    reached : bool
        The agent stands on the goal at the end.
    cost : float
        Realised traversal cost of the walked path.
    path : ndarray of int64
        Walked nodes, start first.
    intended : list of (int, ndarray)
        Every plan the agent made, with the step at which it was made.
    replans : int
        Plans made after the first one.
    plan_ms : float
        Wall time in ``begin``, ``plan`` and ``needs_replan`` (milliseconds).
    steps : int
        Edges walked.
    vantage_points : list of int
        See the module docstring.
    observed_blocked : ndarray of int64
        Blocked undirected edges the agent observed, in order of discovery.
    connected : bool
        The true (blocked) graph connects every stop to the next (start and
        goal, without waypoints).
    true_cost : float
        Shortest tour on the true graph through the stops in the order flown
        (``inf`` when not connected); ``cost >= true_cost`` always.
    status : MissionStatus
        ``"reached"``, ``"cut-off"``, ``"waypoint-cut-off"`` or ``"step-limit"``.
    blocked : tuple
        The realisation (blocked obstacle indices), when given as one.
    plans : list of Plan
        The agent's plans themselves (cost, obs_reward, reward, info).
    waypoints : tuple of int
        The waypoints in the order flown (the scenario's).
    waypoint_steps : tuple of int
        Index into ``path`` at which each waypoint was reached, in order;
        shorter than ``waypoints`` when the mission ended first.
    """

    agent: str
    reached: bool
    cost: float
    path: np.ndarray
    intended: list
    replans: int
    plan_ms: float
    steps: int
    vantage_points: list
    observed_blocked: np.ndarray
    connected: bool = True
    true_cost: float = float("nan")
    status: MissionStatus = MissionStatus.REACHED
    blocked: tuple = ()
    plans: list = field(default_factory=list, repr=False)
    waypoints: tuple = ()
    waypoint_steps: tuple = ()

    def __bool__(self):
        return self.reached

    def legs(self) -> list:
        """The walked path split per leg: ``path`` from each stop reached to the next
        (consecutive legs share the waypoint); the last piece ends where the mission ended."""
        cuts = [0, *self.waypoint_steps, len(self.path) - 1]
        return [self.path[a:b + 1] for a, b in zip(cuts[:-1], cuts[1:])]


def _blocked_mask(scenario, blocked):
    if isinstance(blocked, np.ndarray) and blocked.dtype == bool:
        if blocked.shape != (scenario.graph.n_edges,):
            raise InvalidParameterError(f"blocked mask must have shape ({scenario.graph.n_edges},), got {blocked.shape}")
        return blocked.copy(), ()
    real = tuple(int(i) for i in blocked)
    return scenario.blocked_mask(real), real


def run_mission(scenario, blocked, agent: Agent, rng: np.random.Generator, *, max_steps=None) -> Mission:
    """Fly ``agent`` on ``scenario`` with the obstacles of ``blocked`` blocked.

    The mission visits ``scenario.stops`` in order, one leg per pair of
    consecutive stops, with one :class:`~terrainnav.planning.base.Knowledge`
    throughout: blockages and the observed indicator carry over from leg to
    leg.  ``Knowledge.goal`` (and ``Knowledge.leg``) name the current leg's
    target; when a waypoint is reached the agent's ``begin_leg`` runs, then
    it plans the next leg (a plan counted in ``replans``, which counts every
    plan after the first, over all legs).

    Parameters
    ----------
    scenario : Scenario
    blocked : sequence of int, or ndarray of bool, shape (n_edges,)
        A realisation (indices of blocked obstacles) or a mask of blocked edges.
    agent : Agent
    rng : numpy.random.Generator
        Handed to ``agent.begin`` (the reward agent's tree sampling).
    max_steps : int, optional
        Step limit (default ``(10 * n_nodes + 1000)`` per leg).

    Returns
    -------
    Mission

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario, Obstacle
    >>> from terrainnav.planning.agents import ShortestPathAgent
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 2.0, 2.0])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.5),))  # edge 2 is 1-3
    >>> m = run_mission(s, [0], ShortestPathAgent(), np.random.default_rng(0))
    >>> m.path.tolist(), m.cost, m.replans, m.reached
    ([0, 1, 0, 2, 3], 6.0, 1, True)
    >>> m = run_mission(s.with_waypoints([2]), [], ShortestPathAgent(), np.random.default_rng(0))
    >>> m.path.tolist(), m.waypoint_steps, [leg.tolist() for leg in m.legs()]
    ([0, 2, 3], (1,), [[0, 2], [2, 3]])
    """
    check_generator(rng)
    g = scenario.graph
    vis = scenario.visibility
    blocked_mask, real = _blocked_mask(scenario, blocked)
    stops = scenario.stops
    last = len(stops) - 2                      # index of the final leg
    limit = (10 * g.n_nodes + 1000) * (last + 1) if max_steps is None else int(max_steps)
    uncertain = scenario.uncertain_mask()
    true_cost, connected = tour_cost(g, stops, open_mask=~blocked_mask)

    open_mask = np.ones(g.n_edges, dtype=bool)
    observed = np.zeros(g.n_edges, dtype=bool)
    node = scenario.start
    walked = [node]
    know = Knowledge(scenario, node, open_mask, observed, 0, walked, goal=stops[1], leg=0)
    ms = 0.0
    t0 = time.perf_counter()
    agent.begin(scenario, rng)
    plan = agent.plan(know)
    ms += (time.perf_counter() - t0) * 1e3
    # what this mission observes: the edges that may be blocked, plus those the agent reads
    eyes = _Eyes(vis, scenario.obstacle_mask() | blocked_mask, agent.interest())
    plans, intended = [], []
    if plan is not None:
        plans.append(plan)
        intended.append((0, np.asarray(plan.path, dtype=np.int64)))
    path, pos = (intended[-1][1] if intended else None), 0
    cost = 0.0
    replans = 0
    vantage, found, reached_at = [], [], []
    status = MissionStatus.REACHED if plan is not None else _cut_off(0, last)
    while plan is not None:
        # observe
        row = eyes.row(node)
        new = row[~observed[row]]
        observed[new] = True
        newly_blocked = new[blocked_mask[new]]
        open_mask[newly_blocked] = False
        found.extend(newly_blocked.tolist())
        if len(new):
            far = new[uncertain[new]]
            if len(far):
                ends = g.edges[far]
                if np.any((ends[:, 0] != node) & (ends[:, 1] != node)):
                    vantage.append(node)
        if node == know.target:
            if know.leg == last:
                break
            reached_at.append(know.step)       # a waypoint: the next leg starts here
            know.leg += 1
            know.goal = stops[know.leg + 1]
            t0 = time.perf_counter()
            agent.begin_leg(know)
            ms += (time.perf_counter() - t0) * 1e3
            eyes.widen(agent.interest(), np.unique(np.asarray(walked, dtype=np.int64)), observed)
            again = True
            t0 = time.perf_counter()
        else:
            remaining = path[pos:]
            t0 = time.perf_counter()
            again = len(remaining) < 2 or agent.needs_replan(know, newly_blocked, remaining)
            if not again:
                ms += (time.perf_counter() - t0) * 1e3
        if again:
            plan = agent.plan(know)
            replans += 1
            ms += (time.perf_counter() - t0) * 1e3
            if plan is None:
                status = _cut_off(know.leg, last)
                break
            p = np.asarray(plan.path, dtype=np.int64)
            if len(p) == 0 or p[0] != node:
                raise RuntimeError(f"agent {agent.name!r} planned a path that does not start at its node {node}")
            plans.append(plan)
            intended.append((know.step, p))
            path, pos = p, 0
            if len(path) < 2:
                raise RuntimeError(f"agent {agent.name!r} planned an empty route at node {node}")
        if know.step >= limit:
            status = MissionStatus.STEP_LIMIT
            break
        nxt = int(path[pos + 1])
        k = g.slots(node, nxt)
        e = int(g.edge_id[k])
        if blocked_mask[e] or not open_mask[e]:
            raise RuntimeError(f"agent {agent.name!r} tried to cross blocked edge {e} ({node} -> {nxt})")
        cost += float(g.cost[k])
        node = nxt
        pos += 1
        walked.append(node)
        know.node = node
        know.step += 1
    reached = know.leg == last and node == scenario.goal
    if not reached and status == MissionStatus.REACHED:
        status = MissionStatus.CUT_OFF
    return Mission(agent=agent.name, reached=reached, cost=cost, path=np.asarray(walked, dtype=np.int64),
                   intended=intended, replans=replans, plan_ms=ms, steps=know.step,
                   vantage_points=vantage, observed_blocked=np.asarray(found, dtype=np.int64),
                   connected=connected, true_cost=float(true_cost), status=status, blocked=real, plans=plans,
                   waypoints=scenario.waypoints, waypoint_steps=tuple(reached_at))


def _cut_off(leg, last) -> MissionStatus:
    """The status of a mission whose known graph no longer reaches the target of ``leg``."""
    return MissionStatus.CUT_OFF if leg == last else MissionStatus.WAYPOINT_CUT_OFF


class _Eyes:
    """What a mission observes at a node: every edge, or (when the agent names the
    edges it reads) the edges that may be blocked plus those."""

    def __init__(self, vis, fixed, interest):
        self.vis, self.fixed = vis, fixed
        self.mask = None if interest is None else fixed | np.asarray(interest, dtype=bool)
        self.watch = None if self.mask is None else vis.targets(self.mask)

    def row(self, node):
        return self.vis.row(node) if self.watch is None else self.vis.seen([node], self.watch)[1]

    def widen(self, interest, walked, observed) -> None:
        """Watch the edges of a new ``interest`` too, marking in ``observed`` those of them
        that the ``walked`` nodes already saw, so the indicator is as if watched from the start."""
        if self.mask is None:
            return
        want = np.ones_like(self.mask) if interest is None else self.fixed | np.asarray(interest, dtype=bool)
        added = want & ~self.mask
        if not added.any():
            return
        observed[self.vis.seen(walked, self.vis.targets(added))[1]] = True
        self.mask = self.mask | added
        self.watch = None if self.mask.all() else self.vis.targets(self.mask)
