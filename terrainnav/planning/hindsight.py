"""Hindsight optimisation (HOP): plan on the mean of K sampled worlds' shortest-path distances.

HOP and optimistic rollout (ORO, :mod:`terrainnav.planning.rollout`) are the
sampling baselines of the Canadian traveller literature (Eyerich, Keller and
Helmert, AAAI 2010).  Both are given the blockage prior, as RPP is, and both
decide from ``K`` *worlds* drawn from the posterior of what the agent knows:

- **What is known.**  An obstacle is *known open* when one of its edges has
  been seen open, *known blocked* when an edge seen blocked belongs to it and
  to no other obstacle that may still be blocked; an edge seen blocked that
  several such obstacles share is a constraint (at least one of them is
  blocked).  Every other obstacle is free, blocked with its prior ``p``
  independently (``p = 1`` obstacles are blocked, ``p = 0`` open).  Edges seen
  blocked stay closed in every world.
- **Sampling** (:class:`WorldSampler`).  Worlds are drawn from the agent's
  generator, one uniform per free obstacle per draw, and kept when they meet
  the constraints and connect the agent's node to its target
  (``Knowledge.target``); each kept world's distances to the target come
  from one reverse Dijkstra.  At most ``tries`` draws are made; when fewer
  than ``K`` worlds are kept the agent decides on those it has, and with none
  (the true world may cut the target off) it decides on the *optimistic
  world*: the known graph, every edge not seen blocked open.  Worlds are drawn again
  only when what is known changes (the key of :meth:`WorldSampler.state`):
  between two such changes the agent keeps its worlds and its decisions.
- **HOP** (:class:`HOPAgent`) moves from ``x`` to the neighbour ``u``
  minimising ``c(x, u) + mean_w d_w(u)`` (``d_w`` the distance to the target
  in world ``w``).  Its plan is that greedy descent followed from its node
  until the target, on the known graph; if the descent would revisit a node
  of the plan, or meets only neighbours some world cuts off, the plan goes on
  along the known graph's shortest path from there.  It replans whenever what
  is known changes.

Either policy reaches the target whenever the true world connects it: every
plan is a finite path on the known graph ending at the target, and the agent
replans only when a new observation changes what it knows, which happens
finitely often.
"""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import InvalidParameterError, InvalidScenarioError
from .base import Agent, Knowledge, Plan
from .sampling import shortest_distances, shortest_path
from .worlds import check_prior

#: Default number of sampled worlds.
DEFAULT_K = 32
#: Default draw budget per sample, as a multiple of K.
TRIES_PER_WORLD = 20


def _check_count(value, name, lo, hi):
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)) or not lo <= value <= hi:
        raise InvalidParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


class WorldSampler:
    """Worlds consistent with a :class:`Knowledge`, conditioned on reaching its target.

    Parameters
    ----------
    scenario : Scenario
    prior : array of float, shape (n_obstacles,)
        Blockage probability of each obstacle.
    """

    def __init__(self, scenario, prior):
        p = check_prior(prior)
        if len(p) != scenario.n_obstacles:
            raise InvalidScenarioError(f"the prior has {len(p)} probabilities but the scenario has "
                                       f"{scenario.n_obstacles} obstacles")
        self.scenario, self.p = scenario, p
        g = scenario.graph
        sizes = np.array([len(o.edges) for o in scenario.obstacles], dtype=np.int64)
        self.ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.edges = (np.concatenate([o.edges for o in scenario.obstacles]) if len(sizes)
                      else np.empty(0, np.int64)).astype(np.int64)
        self.owner = np.repeat(np.arange(len(sizes)), sizes)
        self.in_obstacle = np.zeros(g.n_edges, dtype=bool)
        self.in_obstacle[self.edges] = True
        owners = np.bincount(self.edges, minlength=g.n_edges)
        #: Per edge: its obstacle when exactly one holds it, else -1.
        self.only_owner = np.full(g.n_edges, -1, dtype=np.int64)
        one = owners[self.edges] == 1
        self.only_owner[self.edges[one]] = self.owner[one]
        self.shared = owners > 1

    def _any(self, edge_flags):
        """Per obstacle: any of its edges flagged."""
        hit = np.zeros(len(self.p), dtype=bool)
        sel = edge_flags[self.edges]
        hit[self.owner[sel]] = True
        return hit

    def state(self, knowledge: Knowledge):
        """``(forced_open, forced_blocked, constraints)`` and a hashable key of them and the target.

        ``constraints`` is a tuple of obstacle-index tuples, each needing at
        least one blocked obstacle.
        """
        seen_open = knowledge.observed & knowledge.open_mask
        seen_blocked = ~knowledge.open_mask & self.in_obstacle
        forced_open = self._any(seen_open) | (self.p <= 0)
        forced_blocked = np.zeros(len(self.p), dtype=bool)
        single = self.only_owner[seen_blocked & ~self.shared]
        forced_blocked[single[~forced_open[single]]] = True
        constraints = set()
        for e in np.flatnonzero(seen_blocked & self.shared):
            owners = np.flatnonzero(self.edges == e)
            cands = tuple(sorted(int(o) for o in self.owner[owners] if not forced_open[o]))
            if len(cands) == 1:
                forced_blocked[cands[0]] = True
            elif len(cands) > 1:
                constraints.add(cands)
        forced_blocked |= (self.p >= 1) & ~forced_open
        constraints = tuple(sorted(c for c in constraints if not forced_blocked[list(c)].any()))
        explained = np.zeros(len(knowledge.open_mask), dtype=bool)
        explained[self.edges[forced_blocked[self.owner]]] = True
        # edges seen blocked that no known-blocked obstacle holds (shared, outside every obstacle, or against the prior)
        other = np.flatnonzero(~knowledge.open_mask & ~explained)
        key = (knowledge.target, forced_open.tobytes(), forced_blocked.tobytes(), constraints, other.tobytes())
        return forced_open, forced_blocked, constraints, key

    def draw(self, knowledge: Knowledge, rng, k: int, tries: int):
        """Up to ``k`` worlds: ``(open_masks (m, n_edges), distances (m, n_nodes), draws made)``.

        ``open_masks[i]`` is world ``i``'s open edges, ``distances[i]`` every
        node's least cost to the target in it.  ``m = 0`` when no draw of
        ``tries`` connects the node to the target.
        """
        g = self.scenario.graph
        forced_open, forced_blocked, constraints, _ = self.state(knowledge)
        free = np.flatnonzero(~forced_open & ~forced_blocked)
        base = knowledge.open_mask.copy()
        base[self._edges_of(np.flatnonzero(forced_blocked))] = False
        masks, fields = [], []
        draws = 0
        while len(masks) < k and draws < tries:
            draws += 1
            blocked = free[rng.random(len(free)) < self.p[free]]
            if constraints:
                on = np.zeros(len(self.p), dtype=bool)
                on[blocked] = True
                on |= forced_blocked
                if not all(on[list(c)].any() for c in constraints):
                    continue
            world = base.copy()
            world[self._edges_of(blocked)] = False
            d = shortest_distances(g, knowledge.target, open_mask=world, reverse=True)
            if np.isfinite(d[knowledge.node]):
                masks.append(world)
                fields.append(d)
        if not masks:
            return np.empty((0, g.n_edges), bool), np.empty((0, g.n_nodes)), draws
        return np.array(masks), np.array(fields), draws

    def _edges_of(self, obstacles):
        if len(obstacles) == 0:
            return np.empty(0, np.int64)
        return np.concatenate([self.edges[self.ptr[o]:self.ptr[o + 1]] for o in obstacles])

    def optimistic(self, knowledge: Knowledge):
        """The optimistic world, the known graph (every edge not seen blocked open), as
        ``(mask (1, n_edges), distances (1, n_nodes))``."""
        world = knowledge.open_mask.copy()
        d = shortest_distances(self.scenario.graph, knowledge.target, open_mask=world, reverse=True)
        return world[None, :], d[None, :]


class HindsightAgent(Agent):
    """What HOP and ORO share: the prior, K, the draw budget, the kept worlds and their key.

    Parameters
    ----------
    prior : array of float, shape (n_obstacles,)
        Blockage probability of each obstacle (``scenario.probabilities``).
    k : int, default 32
        Worlds per sample, 1..4096.
    tries : int, optional
        Draws per sample before giving up on more connected worlds, ``k..10**6``
        (default ``20 * k``).
    """

    def __init__(self, prior, *, k: int = DEFAULT_K, tries: int | None = None):
        self.prior = check_prior(prior)
        self.k = _check_count(k, "k (sampled worlds)", 1, 4096)
        self.tries = TRIES_PER_WORLD * self.k if tries is None else _check_count(tries, "tries", self.k, 10 ** 6)
        self._sampler = None
        self._rng = None
        self._key = None
        self._none = None
        #: This mission's sampling: samples drawn, draws made, samples that fell back to the optimistic world.
        self.stats = {"samples": 0, "draws": 0, "fallbacks": 0}

    def interest(self):
        """No edge beyond those that may be blocked (``None`` before :meth:`begin`)."""
        return self._none

    def begin(self, scenario, rng: np.random.Generator) -> None:
        if len(self.prior) != scenario.n_obstacles:
            raise InvalidScenarioError(f"agent {self.name!r}: the prior has {len(self.prior)} probabilities but "
                                       f"the scenario has {scenario.n_obstacles} obstacles")
        if self._sampler is None or self._sampler.scenario is not scenario:
            self._sampler = WorldSampler(scenario, self.prior)
            self._prepare(scenario)
        self._rng = rng
        self._key = None
        self._none = np.zeros(scenario.graph.n_edges, dtype=bool)
        self.stats = {"samples": 0, "draws": 0, "fallbacks": 0}

    def _prepare(self, scenario) -> None:
        """Per-scenario work kept across missions (none here)."""

    def _worlds(self, knowledge: Knowledge) -> bool:
        """Draw worlds again when what is known changed; True when it did."""
        key = self._sampler.state(knowledge)[3]
        if key == self._key:
            return False
        masks, fields, draws = self._sampler.draw(knowledge, self._rng, self.k, self.tries)
        self.stats["samples"] += 1
        self.stats["draws"] += draws
        if len(masks) == 0:
            self.stats["fallbacks"] += 1
            masks, fields = self._sampler.optimistic(knowledge)
        self.masks, self.fields, self._key = masks, fields, key
        self._changed(knowledge)
        return True

    def _changed(self, knowledge: Knowledge) -> None:
        """Hook: the worlds were drawn again."""

    def belief_changed(self, knowledge: Knowledge) -> bool:
        """What is known changed since the worlds were drawn."""
        return self._sampler.state(knowledge)[3] != self._key

    def needs_replan(self, knowledge, newly_blocked, remaining) -> bool:
        """Replan when what is known changed, or (the default rule) a blocked edge lies on the rest of the plan."""
        return self.belief_changed(knowledge) or super().needs_replan(knowledge, newly_blocked, remaining)

    def _optimistic_path(self, knowledge, node):
        return shortest_path(knowledge.scenario.graph, node, knowledge.target, open_mask=knowledge.open_mask)[0]


class HOPAgent(HindsightAgent):
    """Hindsight optimisation: descend ``c(x, u) + mean_w d_w(u)`` (module docstring).

    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario, Obstacle
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 1.5, 1.5])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.9),))  # edge 2 is 1-3
    >>> a = HOPAgent(s.probabilities, k=8); a.begin(s, np.random.default_rng(0))
    >>> a.plan(Knowledge(s, 0, np.ones(4, bool), np.zeros(4, bool))).path.tolist()
    [0, 2, 3]
    """

    name = "hop"

    def plan(self, knowledge: Knowledge) -> Plan | None:
        g = knowledge.scenario.graph
        if self._optimistic_path(knowledge, knowledge.node) is None:
            return None
        self._worlds(knowledge)
        mean = self.fields.mean(axis=0)
        path, cut = descend(g, knowledge.open_mask, mean, knowledge.node, knowledge.target)
        if cut is not None:
            rest = self._optimistic_path(knowledge, cut)
            path = np.concatenate([path, rest[1:]])
        cost = g.path_cost(path)
        return Plan(path, cost, 0.0, -cost, {"worlds": len(self.fields), "expected": float(mean[knowledge.node]),
                                             "cut": -1 if cut is None else int(cut)})


def descend(graph, open_mask, value, node, target):
    """The greedy descent ``x -> argmin_u c(x, u) + value[u]`` over open edges, from ``node``.

    Returns ``(path, cut)``: the path walked, ending at ``target`` (``cut`` is
    None) or at the node ``cut`` where the next step would revisit the path or
    every neighbour has an infinite value.  Ties go to the lowest CSR slot.
    """
    path = [int(node)]
    on = {int(node)}
    x = int(node)
    while x != target:
        lo, hi = graph.indptr[x], graph.indptr[x + 1]
        ok = open_mask[graph.edge_id[lo:hi]]
        q = np.where(ok, graph.cost[lo:hi] + value[graph.indices[lo:hi]], np.inf)
        j = int(np.argmin(q)) if len(q) else 0
        if not len(q) or not np.isfinite(q[j]) or int(graph.indices[lo + j]) in on:
            return np.array(path, dtype=np.int64), x
        x = int(graph.indices[lo + j])
        path.append(x)
        on.add(x)
    return np.array(path, dtype=np.int64), None
