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

import logging
import math
import numbers
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..errors import BudgetExceeded, InvalidScenarioError
from .base import Agent, Knowledge, Plan

log = logging.getLogger(__name__)

SCORES = ("sum", "product")
METHODS = ("batched", "loop")
#: Nodes per block-diagonal Dijkstra call of the batched method (~32k measured fastest
#: on the 144-node plateau map: larger graphs make scipy's heap slower per node).
BATCH_NODES = 1 << 15
#: Worlds are int64 bit sets.
MAX_UNCERTAIN = 62


# -- pure helpers ------------------------------------------------------------
def world_probabilities(p) -> np.ndarray:
    """Probability of each of the ``2**N`` worlds of independent obstacles.

    Parameters
    ----------
    p : array of float, shape (N,)
        Blockage probability of each uncertain obstacle.

    Returns
    -------
    ndarray of float64, shape (2**N,)
        Entry ``w`` is the probability that exactly the obstacles whose bits
        are set in ``w`` are blocked (bit ``i`` = obstacle ``i``).

    >>> world_probabilities([0.5, 0.25]).tolist()
    [0.375, 0.375, 0.125, 0.125]
    """
    out = np.ones(1)
    for q in np.asarray(p, dtype=np.float64).ravel():
        out = np.concatenate([out * (1.0 - q), out * q])
    return out


def entropy_bits(prob) -> float:
    """Shannon entropy (bits) of the distribution ``prob`` (normalised here).

    >>> entropy_bits([1, 1, 1, 1])
    2.0
    """
    q = np.asarray(prob, dtype=np.float64)
    q = q[q > 0] / q.sum()
    return float(-(q * np.log2(q)).sum()) + 0.0


def conditional_entropy(prob, outcome) -> float:
    """``H(W | O)`` in bits for worlds ``W`` with weights ``prob`` and labels ``outcome``.

    ``O`` is a function of ``W`` (the view at a node), so ``H(W | O) =
    H(W) - H(O)`` with ``P(o) = sum of the probabilities of the worlds whose
    outcome is o`` -- every outcome weighted by its probability.

    Parameters
    ----------
    prob : array of float, shape (K,)
        World probabilities (any positive scale).
    outcome : array, shape (K,) or (K, m)
        The outcome of each world (rows compared whole when 2-D).

    >>> conditional_entropy([0.25, 0.25, 0.25, 0.25], [0, 0, 1, 1])
    1.0
    >>> conditional_entropy([0.5, 0.25, 0.25], [0, 1, 1])   # H = 0.5*0 + 0.5*1
    0.5
    """
    q = np.asarray(prob, dtype=np.float64)
    q = q / q.sum()
    o = np.asarray(outcome)
    _, inv = np.unique(o, axis=0 if o.ndim > 1 else None, return_inverse=True)
    p_out = np.bincount(inv.ravel(), weights=q)
    return max(0.0, entropy_bits(q) - entropy_bits(p_out))


def _reverse_arcs(graph):
    """The transpose of the graph's arcs, sorted by tail: (tail, head, cost, edge, indptr)."""
    src = np.repeat(np.arange(graph.n_nodes, dtype=np.int64), np.diff(graph.indptr))
    order = np.lexsort((src, graph.indices))
    tail, head = graph.indices[order], src[order]
    indptr = np.zeros(graph.n_nodes + 1, dtype=np.int64)
    np.cumsum(np.bincount(tail, minlength=graph.n_nodes), out=indptr[1:])
    return tail, head, graph.cost[order], graph.edge_id[order], indptr


def world_distances(graph, target, worlds, edge_bits, *, always_blocked=None, columns=None,
                    method="batched", batch_nodes=BATCH_NODES, dtype=np.float64) -> np.ndarray:
    """Shortest-path cost from nodes to ``target`` in each of many worlds.

    Parameters
    ----------
    graph : Graph
    target : int
        The node distances are measured to (RPP's goal).
    worlds : array of int64, shape (K,)
        Worlds as bit sets of blocked uncertain obstacles.
    edge_bits : array of int64, shape (n_edges,)
        For each undirected edge, the bits of the obstacles containing it; the
        edge is blocked in world ``w`` when ``w & edge_bits[e] != 0``.
    always_blocked : array of bool, shape (n_edges,), optional
        Edges blocked in every world (obstacles with ``p == 1``).
    columns : array of int64, optional
        Nodes to report (default all).
    method : {"batched", "loop"}
        ``"batched"`` stacks up to ``batch_nodes // n_nodes`` worlds into one
        block-diagonal graph and runs one multi-source Dijkstra (scipy) from
        their copies of ``target``; ``"loop"`` runs one Dijkstra per world.
        Both give the same numbers.
    dtype : numpy dtype
        Of the result (RPP stores float32 to halve its memory).

    Returns
    -------
    ndarray, shape (K, len(columns))
        ``inf`` where ``target`` is unreachable.

    >>> from terrainnav.graph import Graph
    >>> g = Graph.from_edges(3, [(0, 1), (1, 2), (0, 2)], [1.0, 1.0, 5.0])
    >>> bits = np.array([1, 0, 0])           # edge 0-1 is obstacle 0
    >>> world_distances(g, 2, np.array([0, 1]), bits).tolist()
    [[2.0, 1.0, 0.0], [5.0, 1.0, 0.0]]
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    n = graph.n_nodes
    cols = np.arange(n) if columns is None else np.asarray(columns, dtype=np.int64)
    worlds = np.asarray(worlds, dtype=np.int64).ravel()
    tail, head, cost, edge, indptr = _reverse_arcs(graph)
    keep = np.ones(len(tail), bool) if always_blocked is None else ~np.asarray(always_blocked, bool)[edge]
    # Arcs blocked in no world are handled once; only the others are masked per world.
    tail, head, cost, arc_bits = tail[keep], head[keep], cost[keep], np.asarray(edge_bits, np.int64)[edge[keep]]
    starts = np.searchsorted(tail, np.arange(n + 1))   # row boundaries of the kept arcs
    out = np.empty((len(worlds), len(cols)), dtype=dtype)
    if method == "loop":
        for i, w in enumerate(worlds):
            ok = (arc_bits & w) == 0
            c = np.concatenate([[0], np.cumsum(ok)])
            ip = c[starts]
            m = sp.csr_array((cost[ok], head[ok], ip), shape=(n, n))
            out[i] = dijkstra(m, directed=True, indices=int(target))[cols]
        return out
    # Strategy: K worlds at a time become one block-diagonal CSR graph (world k
    # owns nodes k*n .. k*n+n-1) whose structure is built once; a world's
    # blocked arcs get weight inf (never relaxed), so each chunk only rewrites
    # the weights.  One min_only Dijkstra from the K copies of the target
    # reaches every block from its own copy only (blocks are disconnected).
    per = max(1, min(int(batch_nodes) // max(n, 1), len(worlds)))
    a = len(tail)
    base_ip = starts                                                      # (n + 1,) into kept arcs
    ip = (base_ip[None, :-1] + (np.arange(per, dtype=np.int64) * a)[:, None]).ravel()
    ip = np.concatenate([ip, [per * a]])
    idx = (head[None, :] + (np.arange(per, dtype=np.int64) * n)[:, None]).ravel()
    m = sp.csr_array((np.tile(cost, per), idx, ip), shape=(per * n, per * n))
    sources = int(target) + n * np.arange(per)
    for lo in range(0, len(worlds), per):
        w = worlds[lo:lo + per]
        k = len(w)
        if k < per:                                                       # pad the last chunk
            w = np.concatenate([w, np.zeros(per - k, dtype=np.int64)])
        m.data = np.where((arc_bits[None, :] & w[:, None]) == 0, cost[None, :], np.inf).ravel()
        d = dijkstra(m, directed=True, indices=sources, min_only=True)
        out[lo:lo + k] = d.reshape(per, n)[:k, cols]
    return out


def _known_path(graph, open_mask, source, target=None):
    """Distances and predecessors from ``source`` on the graph of ``open_mask`` edges."""
    ok = np.asarray(open_mask, bool)[graph.edge_id]
    c = np.concatenate([[0], np.cumsum(ok)])
    m = sp.csr_array((graph.cost[ok], graph.indices[ok], c[graph.indptr]),
                     shape=(graph.n_nodes, graph.n_nodes))
    dist, pred = dijkstra(m, directed=True, indices=int(source), return_predecessors=True)
    return dist, pred


def _walk_back(pred, source, target) -> np.ndarray:
    path = [int(target)]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    return np.array(path[::-1], dtype=np.int64)


def _check_prior(prior) -> np.ndarray:
    try:
        p = np.array(prior, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"prior must be an array of obstacle probabilities, got {prior!r}") from None
    if p.ndim != 1:
        raise ValueError(f"prior must be a 1-D array of obstacle probabilities, got shape {p.shape}")
    bad = ~(np.isfinite(p) & (p >= 0) & (p <= 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"prior[{i}] = {float(p[i])!r} is not a probability in [0, 1]")
    p.flags.writeable = False
    return p


def budget_message(n_uncertain: int, max_worlds: int) -> str:
    """The refusal text of RPP's world budget."""
    return (f"RPP would enumerate 2^{n_uncertain} = {2 ** n_uncertain:,} worlds of {n_uncertain} uncertain "
            f"obstacles, over its limit max_worlds={max_worlds:,}; raise it with RPPAgent(..., "
            f"max_worlds={2 ** n_uncertain}) or the agent spec 'rpp:max_worlds={2 ** n_uncertain}' "
            f"(time and memory grow as 2^N)")


# -- the world model of one scenario ---------------------------------------
class _Worlds:
    """Everything RPP derives from (scenario, prior): cheap parts at once, distances on demand."""

    def __init__(self, scenario, prior, method, batch_nodes):
        g = scenario.graph
        self.scenario, self.graph, self.goal, self.start = scenario, g, scenario.goal, scenario.start
        self.method, self.batch_nodes = method, batch_nodes
        p = prior
        self.uncertain = np.flatnonzero((p > 0) & (p < 1))
        self.n = len(self.uncertain)
        self.always_blocked = scenario.blocked_mask(np.flatnonzero(p >= 1))
        bits = np.zeros(g.n_edges, dtype=np.int64)
        for i, o in enumerate(self.uncertain):
            bits[scenario.obstacles[o].edges] |= np.int64(1) << np.int64(i)
        bits[self.always_blocked] = 0
        self.edge_bits = bits
        unc_edges = np.flatnonzero(bits)
        # Edge classes: edges with the same obstacle bits share their status in every world.
        self.class_bits, inv = np.unique(bits[unc_edges], return_inverse=True)
        self.n_classes = len(self.class_bits)
        self.edge_class = np.full(g.n_edges, -1, dtype=np.int64)
        self.edge_class[unc_edges] = inv
        m = scenario.visibility.matrix()[:, unc_edges]
        onehot = sp.csr_array((np.ones(len(unc_edges)), (np.arange(len(unc_edges)), inv)),
                              shape=(len(unc_edges), self.n_classes))
        self.node_classes = (m.astype(np.float64) @ onehot).toarray() > 0      # (n_nodes, C)
        self.informative = np.flatnonzero(self.node_classes.any(axis=1))
        cols = self.informative if self.start in set(self.informative.tolist()) else \
            np.union1d(self.informative, [self.start])
        self.columns = cols
        self.col_of = np.full(g.n_nodes, -1, dtype=np.int64)
        self.col_of[cols] = np.arange(len(cols))
        self.prob = world_probabilities(p[self.uncertain])
        self.dist = None            # (2**N, len(columns)) float32, filled by ensure()
        self.support = None         # worlds in which the goal is reachable from the start
        self.build_ms = 0.0

    def estimate(self) -> dict:
        """Work and memory of the world distances, before doing them."""
        k = 1 << self.n
        dist = k * len(self.columns) * 4
        return {"n_uncertain": self.n, "worlds": k, "dijkstra_nodes": k * self.graph.n_nodes,
                "dijkstra_arcs": k * self.graph.n_arcs, "distance_bytes": dist,
                # + probabilities, support and one belief (8 bytes per world each)
                "total_bytes": dist + 24 * k}

    def ensure(self):
        if self.dist is not None:
            return False
        t0 = time.perf_counter()
        est = self.estimate()
        log.info("RPP: %d uncertain obstacles -> %d worlds x %d nodes (%.1f MB of distances)",
                 self.n, est["worlds"], self.graph.n_nodes, est["distance_bytes"] / 1e6)
        worlds = np.arange(1 << self.n, dtype=np.int64)
        self.dist = world_distances(self.graph, self.goal, worlds, self.edge_bits,
                                    always_blocked=self.always_blocked, columns=self.columns,
                                    method=self.method, batch_nodes=self.batch_nodes, dtype=np.float32)
        self.support = np.flatnonzero(np.isfinite(self.dist[:, self.col_of[self.start]]))
        self.build_ms = (time.perf_counter() - t0) * 1e3
        return True

    def expected(self, worlds, q, chunk=1 << 12) -> np.ndarray:
        """``sum_w q[w] * dist[w, :]`` accumulated in float64, chunk by chunk.

        Rows are gathered with ``np.take`` into one small reused buffer (4096
        rows measured ~2.5x faster than fancy indexing large chunks).
        """
        acc = np.zeros(self.dist.shape[1])
        buf = np.empty((min(chunk, len(worlds)), self.dist.shape[1]), dtype=self.dist.dtype)
        for lo in range(0, len(worlds), chunk):
            rows = worlds[lo:lo + chunk]
            b = buf[:len(rows)]
            np.take(self.dist, rows, axis=0, out=b)
            acc += q[lo:lo + chunk] @ b.astype(np.float64)
        return acc

    def outcome_keys(self, worlds, classes) -> np.ndarray:
        """One integer (or row) per world: the status of each class of ``classes``."""
        if len(classes) <= 62:
            key = np.zeros(len(worlds), dtype=np.int64)
            for j, c in enumerate(classes):
                key |= ((worlds & self.class_bits[c]) != 0).astype(np.int64) << j
            return key
        return np.packbits((worlds[:, None] & self.class_bits[classes][None, :]) != 0, axis=1)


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
        self.prior = _check_prior(prior)
        if score not in SCORES:
            raise ValueError(f"score must be one of {SCORES}, got {score!r}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        if isinstance(max_worlds, bool) or not isinstance(max_worlds, (numbers.Integral, np.integer)) \
                or max_worlds < 1:
            raise ValueError(f"max_worlds must be an integer >= 1, got {max_worlds!r}")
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
        if len(self.prior) != scenario.n_obstacles:
            raise InvalidScenarioError(f"RPP prior has {len(self.prior)} probabilities but the scenario "
                                       f"has {scenario.n_obstacles} obstacles")
        if not (self.reuse and self._model is not None and self._model.scenario is scenario):
            self._model = _Worlds(scenario, self.prior, self.method, self.batch_nodes)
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
        dist_v, pred = _known_path(m.graph, known, v)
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
            dist, pred = _known_path(m.graph, knowledge.open_mask, v)
            if not np.isfinite(dist[goal]):
                return None
            path = _walk_back(pred, v, goal)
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
                hit = (_walk_back(pred, v, u), float(dist_v[u]), info)
            elif np.isfinite(dist_v[goal]):
                hit = (_walk_back(pred, v, goal), float(dist_v[goal]), {"kind": "goal", "candidates": 0})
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
