"""The RPP baseline (MacDonald et al. 2019): plan over every world of the prior.

RPP is the one planner that is given the blockage prior.  It enumerates the
``2**N`` *worlds* of the ``N`` uncertain obstacles (``0 < p < 1``; obstacles
with ``p == 1`` are always blocked, ``p == 0`` never), and at a *belief node*
``(Y, v)`` -- ``Y`` the worlds still consistent with what has been observed,
``v`` the agent's node -- decides:

- the **known graph** of ``Y`` holds the edges open in every world of ``Y``;
  the agent only ever walks on it;
- a **candidate** vantage node ``u`` is one whose view (the status of the
  uncertain edges in ``vis(u)``) differs across ``Y`` and for which
  ``known(v -> u) + E[d_w(u, goal) | Y] < known(v -> goal)``, ``d_w`` being
  the shortest path in world ``w``;
- with no candidate the agent walks the known-graph shortest path to the goal;
  otherwise it walks to the candidate minimising
  ``known(v -> u) + E[d_w(u, goal) | Y]`` plus (``score="sum"``) or times
  (``score="product"``) the conditional entropy ``H(W | view at u, Y)`` in bits,
  each outcome weighted by its probability.

Worlds are bit sets: bit ``i`` of world ``w`` says that the ``i``-th uncertain
obstacle is blocked.  The prior is conditioned on the mission being feasible
(worlds in which the goal cannot be reached from the start are dropped), so
every expected cost is finite; see ``docs/rpp.md`` for this and the other
choices (lazy policy, timing, memory).
"""

from __future__ import annotations

import math
import numbers
import time

import numpy as np

from ..errors import BudgetExceeded, InvalidParameterError, InvalidScenarioError
from .base import Agent, Knowledge, Plan
from .worlds import BATCH_NODES, METHODS, WorldModel, check_prior, entropy_bits, known_paths, walk_back

SCORES = ("sum", "product")
#: Worlds are int64 bit sets.
MAX_UNCERTAIN = 62


def budget_message(n_uncertain: int, max_worlds: int) -> str:
    """The refusal text of RPP's world budget."""
    return (f"RPP would enumerate 2^{n_uncertain} = {2 ** n_uncertain:,} worlds of {n_uncertain} uncertain "
            f"obstacles, over its limit max_worlds={max_worlds:,}; raise it with RPPAgent(..., "
            f"max_worlds={2 ** n_uncertain}) or the agent spec 'rpp:max_worlds={2 ** n_uncertain}' "
            f"(time and memory grow as 2^N)")


def refuse_waypoints(scenario) -> None:
    """RPP's belief tree and its feasible-world prior are built on the scenario's one start-goal
    pair; refuse (InvalidParameterError) a scenario with waypoints."""
    if getattr(scenario, "waypoints", ()):
        raise InvalidParameterError(
            f"agent 'rpp' plans from the start to the goal only (its prior keeps the worlds in which the goal "
            f"can be reached); it cannot fly a scenario with {len(scenario.waypoints)} waypoint(s)")


# -- the agent ----------------------------------------------------------------
class RPPAgent(Agent):
    """The RPP baseline behind the :class:`~terrainnav.planning.base.Agent` interface.

    Parameters
    ----------
    prior : array of float, shape (n_obstacles,)
        Blockage probability of each obstacle (``scenario.probabilities``).
    score : {"sum", "product"}
        How a candidate's expected cost and conditional entropy combine
        (``"sum"`` as the paper describes RPP).
    max_worlds : int
        Refuse (:class:`~terrainnav.errors.BudgetExceeded`) when the prior has
        more than this many worlds (``2**N``, N = obstacles with ``0 < p < 1``).
    method : {"batched", "loop"}
        How the per-world shortest paths are computed (see :func:`world_distances`).
    reuse : bool
        Keep the world distances and the decisions taken across missions on the
        same scenario object.  Off by default, so that every mission's planning
        time includes all of RPP's work (as the paper reports it per run).

    Notes
    -----
    The policy is built lazily: only the belief nodes the mission actually
    reaches are decided, each when ``plan`` is called there.  The first call
    of a mission computes the ``2**N`` world distances, so its time (measured
    by ``run_mission`` around ``plan``) is where RPP's exponential cost shows.

    >>> agent = RPPAgent([0.5, 0.5, 1.0])
    >>> agent.n_uncertain, agent.n_worlds
    (2, 4)
    """

    name = "rpp"

    def __init__(self, prior, *, score: str = "sum", max_worlds: int = 2 ** 20, method: str = "batched",
                 reuse: bool = False, batch_nodes: int = BATCH_NODES):
        self.prior = check_prior(prior)
        if score not in SCORES:
            raise InvalidParameterError(f"score must be one of {SCORES}, got {score!r}")
        if method not in METHODS:
            raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
        if isinstance(max_worlds, bool) or not isinstance(max_worlds, (numbers.Integral, np.integer)) \
                or max_worlds < 1:
            raise InvalidParameterError(f"max_worlds must be an integer >= 1, got {max_worlds!r}")
        self.score, self.method, self.reuse = score, method, bool(reuse)
        self.max_worlds, self.batch_nodes = int(max_worlds), int(batch_nodes)
        self.n_uncertain = int(((self.prior > 0) & (self.prior < 1)).sum())
        self.n_worlds = 1 << self.n_uncertain
        if self.n_uncertain > MAX_UNCERTAIN:
            raise BudgetExceeded(f"RPP supports at most {MAX_UNCERTAIN} uncertain obstacles (worlds are "
                                 f"int64 bit sets), got {self.n_uncertain}")
        if self.n_worlds > self.max_worlds:
            raise BudgetExceeded(budget_message(self.n_uncertain, self.max_worlds))
        self._model = None
        self._memo = {}
        self._Y = None

    def __repr__(self):
        return f"RPPAgent({self.n_uncertain} uncertain obstacles, score={self.score!r})"

    # -- mission state -------------------------------------------------------
    def begin(self, scenario, rng=None) -> None:
        refuse_waypoints(scenario)
        if len(self.prior) != scenario.n_obstacles:
            raise InvalidScenarioError(f"RPP prior has {len(self.prior)} probabilities but the scenario "
                                       f"has {scenario.n_obstacles} obstacles")
        if not (self.reuse and self._model is not None and self._model.scenario is scenario):
            self._model = WorldModel(scenario, self.prior, self.method, self.batch_nodes)
            self._memo = {}
        self._status = np.full(self._model.n_classes, -1, dtype=np.int8)
        self._Y = None
        self._check_ms = 0.0
        self.decisions = []

    def _observe(self, knowledge) -> bool:
        """Shrink Y to the worlds consistent with ``knowledge``; True if it shrank."""
        m = self._model
        if self._Y is None:
            self._Y = m.support
        seen = knowledge.observed & (m.edge_class >= 0)
        if not seen.any():
            return False
        cls = m.edge_class[seen]
        blocked = ~knowledge.open_mask[seen]
        obs = np.bincount(cls, minlength=m.n_classes) > 0
        blk = np.bincount(cls[blocked], minlength=m.n_classes) > 0
        new = np.flatnonzero(obs & (self._status < 0))
        if len(new) == 0:
            return False
        before = len(self._Y)
        Y = self._Y
        for c in new:
            Y = Y[((Y & m.class_bits[c]) != 0) == blk[c]]
        self._status[new] = blk[new]
        self._Y = Y
        return len(Y) < before

    def interest(self):
        """RPP reads only the uncertain edges, which the mission always watches."""
        return None if self._model is None else np.zeros(self._model.graph.n_edges, dtype=bool)

    def needs_replan(self, knowledge: Knowledge, newly_blocked, remaining) -> bool:
        """Re-decide whenever an observation removes worlds from Y (or blocks the path)."""
        t0 = time.perf_counter()
        shrank = self._model is not None and self._model.dist is not None and self._observe(knowledge)
        self._check_ms += (time.perf_counter() - t0) * 1e3
        return shrank or super().needs_replan(knowledge, newly_blocked, remaining)

    # -- deciding --------------------------------------------------------------
    def known_mask(self, knowledge) -> np.ndarray:
        """Edges open in every world of Y (and not seen blocked): the graph RPP walks on."""
        m = self._model
        anyb = np.bitwise_or.reduce(self._Y) if len(self._Y) else np.int64(0)
        return ~m.always_blocked & ((m.edge_bits & anyb) == 0) & np.asarray(knowledge.open_mask, bool)

    def candidates(self, knowledge: Knowledge) -> dict:
        """Score the vantage nodes at ``knowledge``'s belief node (no path chosen).

        Returns a dict of arrays over the candidates: ``node``, ``known``
        (known-graph cost from the agent), ``expected`` (``E[d_w(u, goal) | Y]``),
        ``entropy`` (``H(W | view at u, Y)``, bits) and ``score``; plus the
        scalars ``worlds`` (``|Y|``) and ``known_goal`` (known-graph cost to the goal).
        """
        m = self._model
        if m is None or m.scenario is not knowledge.scenario:
            self.begin(knowledge.scenario)
            m = self._model
        m.ensure()
        self._observe(knowledge)
        return self._candidates(knowledge)[0]

    def _candidates(self, knowledge):
        m, Y, v = self._model, self._Y, int(knowledge.node)
        known = self.known_mask(knowledge)
        dist_v, pred = known_paths(m.graph, known, v)
        q = m.prob[Y] / m.prob[Y].sum()
        exp = m.expected(Y, q)                                        # over m.columns
        nodes = m.informative[(m.informative != v) & np.isfinite(dist_v[m.informative])]
        via = dist_v[nodes] + exp[m.col_of[nodes]]
        nodes, via = nodes[via < dist_v[m.goal]], via[via < dist_v[m.goal]]
        unknown = self._status < 0
        ent = np.full(len(nodes), np.nan)
        # Candidates that see the same unobserved classes share their outcome
        # partition: one entropy per distinct class set.
        seen = m.node_classes[nodes] & unknown[None, :]
        if len(nodes):
            sets, group = np.unique(np.packbits(seen, axis=1), axis=0, return_inverse=True)
            group = group.ravel()
        else:
            sets, group = np.empty((0, 0), np.uint8), np.empty(0, np.int64)
        h_y = entropy_bits(q)
        for gi in range(len(sets)):
            idx = np.flatnonzero(group == gi)
            cls = np.flatnonzero(seen[idx[0]])
            if len(cls) == 0:
                continue
            key = m.outcome_keys(Y, cls)
            if len(cls) <= 20:                                          # keys < 2**20: count, no sort
                p_out = np.bincount(key, weights=q)
            else:
                _, inv = np.unique(key, axis=0 if key.ndim > 1 else None, return_inverse=True)
                p_out = np.bincount(inv.ravel(), weights=q)
            if (p_out > 0).sum() > 1:                                   # the view splits Y
                ent[idx] = max(0.0, h_y - entropy_bits(p_out))
        ok = np.isfinite(ent)
        nodes, via, ent = nodes[ok], via[ok], ent[ok]
        score = via + ent if self.score == "sum" else via * ent
        table = {"node": nodes, "known": dist_v[nodes], "expected": via - dist_v[nodes], "entropy": ent,
                 "score": score, "worlds": len(Y), "known_goal": float(dist_v[m.goal])}
        return table, dist_v, pred

    def plan(self, knowledge: Knowledge) -> Plan | None:
        """Decide at the belief node ``(Y, knowledge.node)``; walk to a vantage point or the goal."""
        m = self._model
        if m is None or m.scenario is not knowledge.scenario:
            self.begin(knowledge.scenario)
            m = self._model
        built = m.ensure()
        self._observe(knowledge)
        v, goal = int(knowledge.node), m.goal
        extra = {"worlds": int(len(self._Y)), "check_ms": self._check_ms}
        if built:
            extra["build_ms"] = m.build_ms
        self._check_ms = 0.0
        if len(self._Y) == 0:
            # No feasible world of the prior explains the observations (the goal is cut
            # off, or the realisation contradicts the prior): act like SP on what is known.
            dist, pred = known_paths(m.graph, knowledge.open_mask, v)
            if not np.isfinite(dist[goal]):
                return None
            path = walk_back(pred, v, goal)
            return Plan(path, float(dist[goal]), info={**extra, "kind": "fallback-sp"})
        key = (self._status.tobytes(), v, np.asarray(knowledge.open_mask, bool).tobytes())
        hit = self._memo.get(key)
        if hit is None:
            table, dist_v, pred = self._candidates(knowledge)
            if len(table["node"]):
                best = int(np.lexsort((table["node"], table["score"]))[0])
                u = int(table["node"][best])
                info = {"kind": "vantage", "vantage": u, "candidates": len(table["node"]),
                        "expected": float(table["known"][best] + table["expected"][best]),
                        "entropy": float(table["entropy"][best]), "score": float(table["score"][best])}
                hit = (walk_back(pred, v, u), float(dist_v[u]), info)
            elif np.isfinite(dist_v[goal]):
                hit = (walk_back(pred, v, goal), float(dist_v[goal]), {"kind": "goal", "candidates": 0})
            elif self._looks_here(v):
                # Only the node we stand on can tell worlds apart and it has not been
                # observed yet (the first call of a mission): stay and look.
                hit = (np.array([v], dtype=np.int64), 0.0, {"kind": "look", "vantage": v, "candidates": 0})
            else:
                hit = (None, math.inf, {"kind": "leaf"})
            self._memo[key] = hit
        path, cost, info = hit
        self.decisions.append((int(knowledge.step), v, dict(info)))
        if path is None:
            return None
        return Plan(path.copy(), cost, info={**extra, **info})

    def _looks_here(self, v) -> bool:
        m = self._model
        cls = np.flatnonzero(m.node_classes[v] & (self._status < 0))
        if len(cls) == 0:
            return False
        key = m.outcome_keys(self._Y, cls)
        return len(np.unique(key, axis=0 if key.ndim > 1 else None)) > 1
