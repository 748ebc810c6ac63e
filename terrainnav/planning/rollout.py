"""Optimistic rollout (ORO): score each next step by rolling the optimistic policy out in K worlds.

The worlds are :mod:`terrainnav.planning.hindsight`'s (same posterior, same
connectivity conditioning, same fallback, drawn again only when what is
known changes).  At node ``x`` the agent moves to the neighbour ``u``
minimising ``c(x, u) + mean_w R_w(u)``, where ``R_w(u)`` is the cost of the
*optimistic policy* started at ``u`` in world ``w``: walk the known graph's
shortest path, observe through the visibility sets at every node, replan
when an edge of the rest of the path is seen blocked (the SP agent's rule,
played out by :func:`terrainnav._kernels.rollout.rollout_costs`, whose A*
searches may break ties among equal-cost paths otherwise than ``sp``).

ORO decides one step at a time: each plan is ``[x, u]``, so it plans at
every node.  If ``u`` was already visited since what is known last changed
(the decisions would cycle), the plan is instead the known graph's shortest
path to the target, followed until what is known changes; so the walk is
finite and reaches the target whenever the true world connects it.

Cost: ``deg(x) * K`` rollouts per step, each one A* (on the exact distances
of the known graph) per replan of the rollout, plus the walk's observations.
"""

from __future__ import annotations

import numpy as np

from .._kernels import rollout as _rollout
from .base import Knowledge, Plan
from .hindsight import HindsightAgent
from .sampling import shortest_distances


class OROAgent(HindsightAgent):
    """Optimistic rollout (module docstring); parameters as :class:`~terrainnav.planning.hindsight.HindsightAgent`.

    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario, Obstacle
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 1.5, 1.5])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.9),))  # edge 2 is 1-3
    >>> a = OROAgent(s.probabilities, k=8); a.begin(s, np.random.default_rng(0))
    >>> a.plan(Knowledge(s, 0, np.ones(4, bool), np.zeros(4, bool))).path.tolist()
    [0, 2]
    """

    name = "oro"

    def _prepare(self, scenario) -> None:
        g = scenario.graph
        vis = scenario.visibility
        watch = vis.targets(scenario.obstacle_mask())
        self._vis_ptr, self._vis_idx = vis.seen(np.arange(g.n_nodes), watch)
        a, b = g.edges[:, 0], g.edges[:, 1]
        self._edge_slots = np.stack([g.slots(a, b), g.slots(b, a)], axis=1).astype(np.int64)
        self._max_steps = 10 * g.n_nodes + 1000

    def begin(self, scenario, rng) -> None:
        super().begin(scenario, rng)
        self._since = set()
        self.stats["rollouts"] = 0

    def _changed(self, knowledge) -> None:
        self._since = set()
        self._blocked = ~self.masks

    def plan(self, knowledge: Knowledge) -> Plan | None:
        g = knowledge.scenario.graph
        x = knowledge.node
        heur = shortest_distances(g, knowledge.target, open_mask=knowledge.open_mask, reverse=True)
        if not np.isfinite(heur[x]):
            return None
        self._worlds(knowledge)
        self._since.add(x)
        lo, hi = g.indptr[x], g.indptr[x + 1]
        ok = knowledge.open_mask[g.edge_id[lo:hi]] & np.isfinite(heur[g.indices[lo:hi]])
        slots = np.arange(lo, hi)[ok]
        nbrs = g.indices[slots].astype(np.int64)
        blocked = self._blocked & knowledge.open_mask[None, :]
        r = _rollout.rollout_costs(g.indptr, g.indices, g.cost, g.edge_id, g.tails, knowledge.open_mask,
                                   self._edge_slots, blocked, self._vis_ptr, self._vis_idx, nbrs,
                                   knowledge.target, heur, self._max_steps)
        self.stats["rollouts"] += r.size
        scores = g.cost[slots] + r.mean(axis=0)
        j = int(np.argmin(scores))
        u = int(nbrs[j])
        if u in self._since or not np.isfinite(scores[j]):
            path = self._optimistic_path(knowledge, x)
            cost = g.path_cost(path)
            return Plan(path, cost, 0.0, -cost, {"worlds": len(self.masks), "fallback": True})
        cost = float(g.cost[slots[j]])
        return Plan(np.array([x, u], dtype=np.int64), cost, 0.0, -cost,
                    {"worlds": len(self.masks), "expected": float(scores[j]), "fallback": False})
