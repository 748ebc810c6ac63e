"""The Bayes-optimal policy as a table: every knowledge state reachable from a root, and its value.

The worlds are RPP's (:class:`~terrainnav.planning.worlds.WorldModel`): the
``2**N`` blockage patterns of the ``N`` uncertain obstacles (``0 < p < 1``),
kept only where the root reaches the target (the prior conditioned on a
feasible mission) and consistent with what is known at the root.  Edges
blocked together in every world form one *class*; an agent standing on a
node observes the classes it sees (``vis(v)``, as ``run_mission`` delivers
it), so what it knows is a *knowledge state* ``(a, b)``: the classes seen and
those of them seen blocked.

:class:`PolicyTable` builds the policy by exact dynamic programming over
(node, knowledge state), in two passes (kernels in
``terrainnav._kernels.optimal``):

1. **discover** -- from the root, every knowledge state some policy can
   reach with positive probability, each with its *entry nodes* (where the
   state begins: the node whose observation completed it);
2. **solve** -- states from most to least informed; for one state the
   cost-to-go over the nodes that reveal nothing new is a shortest-path
   problem, one multi-source reverse Dijkstra seeded at the goal (0) and at
   every node where something unknown becomes observed (the expectation,
   over what it reveals, of the successor states' values there).

What is stored: per state its key (8 bytes) and entry-pointer (8 bytes),
per (state, entry node) the node (8 bytes) and the value (8 bytes), per
support world its classes and weight (16 bytes); a plan re-solves the
agent's state from its node (one Dijkstra) to read the route.
"""

from __future__ import annotations

import time

import numpy as np

from .._kernels import optimal as K
from .._kernels import optimal_search as S
from ..errors import InvalidParameterError
from .worlds import WorldModel, _reverse_arcs

#: Default limit of knowledge states (3**12 = 531,441 fits: twelve obstacles seen one at a time).
DEFAULT_MAX_STATES = 1_000_000
#: Worlds are enumerated: at most this many uncertain obstacles.
MAX_UNCERTAIN = 24
#: A state's key packs two class bit sets into one int64.
MAX_CLASSES = K.SHIFT


def limit_message(found: int, limit: int, n_uncertain: int, n_classes: int) -> str:
    """The one-line refusal of a table over its state limit."""
    return (f"the optimal policy needs more than {limit:,} knowledge states ({found:,} found before stopping; "
            f"{n_uncertain} uncertain obstacles, {n_classes} edge classes, at most 3^{n_classes} = "
            f"{3 ** n_classes:,}), over its limit max_states={limit:,}; raise it with the agent spec "
            f"'optimal:max_states=N' (time and memory grow with the states)")


def _popcount(x):
    x = np.asarray(x, dtype=np.int64).copy()
    n = np.zeros(x.shape, dtype=np.int64)
    while np.any(x):
        n += x & 1
        x >>= 1
    return n


class PolicyTable:
    """The Bayes-optimal policy from ``root`` to ``target`` on ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        Its obstacle probabilities are the prior.
    target : int, optional
        Where missions end (default the scenario's goal).
    root : int, optional
        Where the policy starts (default the scenario's start), before its
        observation there.
    known : (int, int)
        The knowledge state at the root (class bit sets seen, seen blocked).
    max_states : int
        Refuse (:class:`~terrainnav.errors.InvalidParameterError`) a table of
        more knowledge states.
    prune : bool
        Drop the triggers that cannot start an optimal route (the sure route
        bounds the value above, the optimistic distance the cost from a
        trigger below; ``terrainnav._kernels.optimal_search``); the values
        are the same either way.  Needs every node to see its own edges
        (as every ``Visibility`` constructor makes it), else it is off.

    Attributes
    ----------
    expected_cost : float
        The expected cost of the optimal policy from the root, over the
        support's worlds weighted by their conditional probability (``nan``
        when no world of the prior lets the root reach the target).
    n_states, n_entries, n_worlds : int
    build_ms, discover_ms, solve_ms : float
    """

    def __init__(self, scenario, *, target=None, root=None, known=(0, 0), max_states=DEFAULT_MAX_STATES,
                 prune=True):
        t0 = time.perf_counter()
        g = scenario.graph
        self.scenario = scenario
        self.target = int(scenario.goal if target is None else target)
        self.root = int(scenario.start if root is None else root)
        model = WorldModel(scenario, scenario.probabilities)
        if model.n > MAX_UNCERTAIN:
            raise InvalidParameterError(f"the optimal policy enumerates 2^N worlds: at most {MAX_UNCERTAIN} "
                                        f"uncertain obstacles, got {model.n}")
        if model.n_classes > MAX_CLASSES:
            raise InvalidParameterError(f"the optimal policy supports at most {MAX_CLASSES} edge classes "
                                        f"(groups of edges blocked together), got {model.n_classes}")
        self.n_uncertain, self.n_classes = model.n, model.n_classes
        self.edge_class = model.edge_class
        ecls = model.edge_class.copy()
        ecls[model.always_blocked] = -2
        self.ecls = ecls
        bits = np.int64(1) << np.arange(model.n_classes, dtype=np.int64)
        self.ncls = np.where(model.node_classes, bits[None, :], 0).sum(axis=1).astype(np.int64) \
            if model.n_classes else np.zeros(g.n_nodes, dtype=np.int64)
        worlds = np.arange(1 << model.n, dtype=np.int64)
        wstat = np.zeros(len(worlds), dtype=np.int64)
        for c, cb in enumerate(model.class_bits):
            wstat |= ((worlds & cb) != 0).astype(np.int64) << c
        a0, b0 = (int(x) for x in known)
        keep = (wstat & a0) == b0
        cand = worlds[keep]
        ok = np.zeros(len(cand), dtype=bool)
        S.reaches(g.indptr, g.indices, g.edge_id, model.edge_bits, model.always_blocked, cand, self.root,
                  self.target, ok)
        sup = cand[ok]
        self.wstat = np.ascontiguousarray(wstat[sup])
        self.wprob = np.ascontiguousarray(model.prob[sup])
        self.n_worlds = len(sup)
        tail, head, cost, edge = _reverse_arcs(g)
        self._rev = (np.searchsorted(tail, np.arange(g.n_nodes + 1)).astype(np.int64), np.ascontiguousarray(head),
                     np.ascontiguousarray(cost), np.ascontiguousarray(edge))
        self._fwd = (g.indptr, g.indices, g.cost, g.edge_id)
        arc_cls = ecls[g.edge_id]
        unc = arc_cls >= 0
        sees_own = ((self.ncls[g.tails[unc]] >> arc_cls[unc]) & 1) == 1
        self.prune = bool(prune) and bool(sees_own.all())
        self.keys = np.empty(0, np.int64)
        self.eptr = np.zeros(1, np.int64)
        self.enode = np.empty(0, np.int64)
        self.evalue = np.empty(0)
        self.n_states = self.n_entries = 0
        self.discover_ms = self.solve_ms = 0.0
        self.expected_cost = float("nan")
        if self.n_worlds:
            self._build(a0, b0, int(max_states))
        n, arcs = g.n_nodes, g.n_arcs
        self._work = dict(mark=np.zeros(n, np.int64), trg=np.zeros(n, np.int64), queue=np.empty(n, np.int64),
                          trig=np.empty(n, np.int64), ys=np.empty(max(self.n_worlds, 1), np.int64),
                          okey=np.empty(max(self.n_worlds, 1), np.int64),
                          omass=np.empty(max(self.n_worlds, 1)), dist=np.full(n, np.inf),
                          nxt=np.full(n, -1, np.int64), hk=np.empty(arcs + n + 1), hv=np.empty(arcs + n + 1, np.int64),
                          dsure=np.empty(n), dopt=np.empty(n), dfw=np.empty(n), keep=np.ones(n, bool))
        self._stamp = 0
        self.build_ms = (time.perf_counter() - t0) * 1e3

    def _root_states(self, a0, b0):
        """The states at the root after its observation, with their probabilities."""
        r = int(self.ncls[self.root]) & ~a0
        if r == 0:
            return np.array([a0]), np.array([b0]), np.ones(1)
        okey, inv = np.unique(self.wstat & r, return_inverse=True)
        mass = np.bincount(inv.ravel(), weights=self.wprob)
        return np.full(len(okey), a0 | r, dtype=np.int64), (b0 | okey).astype(np.int64), mass / mass.sum()

    def _build(self, a0, b0, max_states):
        t0 = time.perf_counter()
        ra, rb, rp = self._root_states(a0, b0)
        ns, sa, sb, ptr, node = K.discover(*self._fwd, *self._rev, self.ecls, self.ncls, self.target, self.prune,
                                           self.wstat, self.wprob, ra, rb, self.root, max_states)
        if ns > max_states:
            raise InvalidParameterError(limit_message(ns, max_states, self.n_uncertain, self.n_classes))
        keys = (sa << K.SHIFT) | sb
        perm = np.argsort(keys, kind="stable")
        self.keys = keys[perm]
        lens = np.diff(ptr)[perm]
        self.eptr = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        self.enode = node[np.repeat(ptr[:-1][perm] - self.eptr[:-1], lens) + np.arange(self.eptr[-1])]
        self.n_states, self.n_entries = int(ns), int(len(self.enode))
        t1 = time.perf_counter()
        self.discover_ms = (t1 - t0) * 1e3
        order = np.argsort(-_popcount(self.keys >> K.SHIFT), kind="stable")
        self.evalue, missing = K.solve_all(*self._fwd, *self._rev, self.ecls, self.ncls, self.target, self.prune,
                                           self.wstat, self.wprob, self.keys, self.eptr, self.enode, order)
        if missing:
            raise RuntimeError(f"optimal policy table is inconsistent: {missing} successor values missing")
        self.solve_ms = (time.perf_counter() - t1) * 1e3
        vals = [self.value(int(a), int(b), self.root) for a, b in zip(ra, rb)]
        self.expected_cost = float(np.dot(rp, vals))

    @property
    def nbytes(self) -> int:
        """Bytes held by the table's arrays."""
        arrays = (self.keys, self.eptr, self.enode, self.evalue, self.wstat, self.wprob, self.ncls, self.ecls)
        return int(sum(a.nbytes for a in arrays) + sum(a.nbytes for a in self._work.values()))

    # -- reading ---------------------------------------------------------------
    def state_of(self, knowledge) -> tuple:
        """``(a, b)``: the classes ``knowledge`` has observed, and those seen blocked."""
        seen = np.asarray(knowledge.observed, bool) & (self.edge_class >= 0)
        cls = self.edge_class[seen]
        if len(cls) == 0:
            return 0, 0
        bit = np.int64(1) << cls
        blocked = ~np.asarray(knowledge.open_mask, bool)[seen]
        return int(np.bitwise_or.reduce(bit)), int(np.bitwise_or.reduce(bit[blocked])) if blocked.any() else 0

    def sees_new(self, a, v) -> int:
        """The classes node ``v`` sees that ``a`` does not hold (non-zero before observing there)."""
        return int(self.ncls[v]) & ~int(a)

    def likeliest(self, a, b, v) -> tuple:
        """The most probable state after observing at ``v`` from ``(a, b)`` (lowest key on ties)."""
        r = self.sees_new(a, v)
        ok = (self.wstat & a) == b
        if r == 0 or not ok.any():
            return a, b
        okey, inv = np.unique(self.wstat[ok] & r, return_inverse=True)
        mass = np.bincount(inv.ravel(), weights=self.wprob[ok])
        return a | r, b | int(okey[int(np.argmax(mass))])

    def value(self, a, b, v) -> float:
        """The stored value of state ``(a, b)`` at its entry node ``v`` (``nan`` when not stored)."""
        key = (int(a) << K.SHIFT) | int(b)
        t = int(np.searchsorted(self.keys, key))
        if t >= len(self.keys) or int(self.keys[t]) != key:
            return float("nan")
        lo, hi = int(self.eptr[t]), int(self.eptr[t + 1])
        j = lo + int(np.searchsorted(self.enode[lo:hi], v))
        return float(self.evalue[j]) if j < hi and int(self.enode[j]) == v else float("nan")

    def decide(self, a, b, v):
        """The optimal route from ``v`` in state ``(a, b)``: ``(path, value)``.

        ``v`` must be an entry node of the state (where its last observation
        was made).  The path ends at the first node that reveals something
        new, or at the target; ``value`` is the expected cost-to-go.  Returns
        ``None`` when the table cannot answer (the state is not in it, ``v``
        is not one of its entries, or a successor's value is missing), and
        ``(None, inf)`` when the target is out of reach.
        """
        key = (int(a) << K.SHIFT) | int(b)
        t = int(np.searchsorted(self.keys, key))
        if t >= len(self.keys) or int(self.keys[t]) != key:
            return None
        srcs = self.enode[self.eptr[t]:self.eptr[t + 1]]
        i = int(np.searchsorted(srcs, v))
        if i >= len(srcs) or int(srcs[i]) != v:
            return None
        w = self._work
        self._stamp += 1
        stamp = self._stamp
        nq, nt, missing = K.solve_one(*self._fwd, *self._rev, self.ecls, self.ncls, self.target, self.prune,
                                      self.wstat, self.wprob, self.keys, self.eptr, self.enode, self.evalue,
                                      np.int64(a), np.int64(b), srcs, w["mark"], w["trg"], stamp, w["queue"],
                                      w["trig"], w["ys"], w["okey"], w["omass"], w["dist"], w["nxt"], w["hk"],
                                      w["hv"], w["dsure"], w["dopt"], w["dfw"], w["keep"])
        try:
            if missing:
                return None
            value = float(w["dist"][v])
            if not np.isfinite(value):
                return None, value
            path = [v]
            x = v
            while x != self.target and w["trg"][x] != stamp:
                x = int(w["nxt"][x])
                path.append(x)
            return np.array(path, dtype=np.int64), value
        finally:
            touched = np.concatenate([w["queue"][:nq], w["trig"][:nt]])
            w["dist"][touched] = np.inf
            w["nxt"][touched] = -1
