"""The order of a scenario's waypoints: as given, or the one of least expected tour cost on the prior.

**Expected tour cost.**  Let the stops be ``s_0 = start``, the waypoints
``s_1 .. s_k`` in some order, ``s_{k+1} = goal``, and ``d_w(a, b)`` the
shortest ``a -> b`` cost in world ``w`` (the graph with the obstacles blocked
in ``w`` removed).  An order ``pi`` costs ``T_w(pi) = sum_i d_w(s_pi(i),
s_pi(i+1))`` in ``w``: what a walker who knew ``w`` would pay.  Its expected
cost is ``E[T_w(pi) | C]`` over worlds drawn from the prior (each obstacle
blocked independently with its ``p``), conditioned on the event ``C`` that
every stop reaches every other one in ``w`` (the worlds in which some order
is feasible).  By linearity it is ``sum_i D[s_pi(i), s_pi(i+1)]`` with
``D[a, b] = E[d_w(a, b) | C]``, so one matrix of expected distances serves
every order, and ordering is an asymmetric path TSP on ``D`` with both ends
fixed.  This is ``min over pi of E[T_w(pi)]``: the order is chosen once,
before walking, and the cost of each order is the clairvoyant cost, a
lower bound of what an agent pays that has to discover the blockages (the
agents' extra cost depends on the order only through where blockages are
found, which this leaves out).

``D`` is exact when the prior has at most ``log2(worlds)`` uncertain obstacles
(``0 < p < 1``): every world is enumerated and weighted by its probability.
Otherwise it is the mean over ``worlds`` worlds drawn with
``seeds.stream(seed, 9, t)``, those outside ``C`` dropped.  Cost: one
Dijkstra per stop but the goal, per distinct world.

**Solvers.**  Up to :data:`MAX_EXACT_WAYPOINTS` waypoints the order is exact
(Held–Karp dynamic programming, ``O(2^k k^2)``).  Above that, only when asked
(``heuristic="2opt"``), a 2-opt local search on ``D`` from the given order:
reverse any run of waypoints whose reversal lowers the expected cost (the
asymmetric cost of the reversed run included), best reversal first, until
none does; never worse than the given order, not guaranteed optimal.  Two
equal stops are never made neighbours (a leg of no length is refused by
:class:`~terrainnav.scenario.Scenario`).  Ties keep the given order.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .._validation import check_positive_int
from ..errors import GoalUnreachable, InvalidParameterError
from .sampling import shortest_distances

#: Most waypoints ordered exactly (Held–Karp).
MAX_EXACT_WAYPOINTS = 12
#: Ways to order the waypoints.
METHODS = ("given", "best")
#: Heuristics for ``method="best"`` above :data:`MAX_EXACT_WAYPOINTS` waypoints.
HEURISTICS = ("2opt",)
#: Worlds averaged (or the most enumerated) for the expected distances.
DEFAULT_WORLDS = 64
#: First key of the streams that draw the prior's worlds.
WORLD_STREAM = 9
#: Relative margin by which another order must beat the given one.
TIE_RTOL = 1e-12


@dataclass(frozen=True)
class WaypointOrder:
    """An order of the waypoints and its expected tour cost.

    ``order`` holds the waypoint node ids in the order to fly; ``expected_cost``
    is the expected tour cost (module docstring) of start, ``order``, goal;
    ``method`` is ``"given"`` or ``"best"``; ``exact`` is True when ``order``
    is proven to minimise the expected cost (Held–Karp), False for the 2-opt
    heuristic and for ``"given"``.  ``worlds`` is the number of worlds the
    expected distances average, ``enumerated`` whether those are every world
    of the prior (an exact expectation) rather than draws.
    """

    order: tuple
    expected_cost: float
    method: str
    exact: bool
    worlds: int = 0
    enumerated: bool = False


def _world_masks(scenario, worlds, seed):
    """``(blocked masks, weights, enumerated)`` of the prior's worlds."""
    from ..seeds import stream

    probs = scenario.probabilities
    uncertain = [i for i, p in enumerate(probs) if 0.0 < p < 1.0]
    always = [i for i, p in enumerate(probs) if p >= 1.0]
    if 2 ** len(uncertain) <= worlds:
        out = []
        for bits in itertools.product((False, True), repeat=len(uncertain)):
            w = 1.0
            real = list(always)
            for i, b in zip(uncertain, bits):
                w *= probs[i] if b else 1.0 - probs[i]
                if b:
                    real.append(i)
            if w > 0:
                out.append((tuple(sorted(real)), w))
        return [scenario.blocked_mask(r) for r, _ in out], np.array([w for _, w in out]), True
    reals = {}
    for t in range(worlds):
        r = scenario.draw_realization(stream(seed, WORLD_STREAM, t))
        reals[r] = reals.get(r, 0.0) + 1.0
    return [scenario.blocked_mask(r) for r in reals], np.array(list(reals.values())), False


def expected_distances(scenario, stops=None, *, worlds=DEFAULT_WORLDS, seed=0):
    """``(D, n_worlds, enumerated)``: ``D[i, j] = E[d_w(stops[i], stops[j]) | C]`` (module docstring).

    ``stops`` defaults to the scenario's; the last stop is the goal and is
    never a source (its row is ``inf`` but for the diagonal).  Two stops on
    one node get ``inf`` between them (they may not be neighbours).  Raises
    :class:`~terrainnav.errors.GoalUnreachable` when no world of the prior
    (or none drawn) connects every stop.
    """
    worlds = check_positive_int(worlds, "worlds")
    stops = list(scenario.stops if stops is None else stops)
    g = scenario.graph
    nodes = np.asarray(stops, dtype=np.int64)
    masks, weights, enumerated = _world_masks(scenario, worlds, seed)
    total = np.zeros((len(stops), len(stops)))
    mass = 0.0
    for mask, w in zip(masks, weights):
        d = np.full((len(stops), len(stops)), math.inf)
        for i, a in enumerate(stops[:-1]):
            d[i] = shortest_distances(g, a, open_mask=~mask)[nodes]
        if not np.isfinite(d[:-1]).all():
            continue                                   # some stop cut off in this world: outside C
        total += w * np.where(np.isfinite(d), d, 0.0)
        mass += w
    if mass == 0.0:
        raise GoalUnreachable(f"no world of the prior{'' if enumerated else f' among {worlds} drawn'} "
                              f"connects every stop (start, waypoints, goal); the order cannot be chosen")
    D = total / mass
    D[-1, :] = math.inf
    same = nodes[:, None] == nodes[None, :]
    D[same] = math.inf
    np.fill_diagonal(D, 0.0)
    return D, len(masks), enumerated


def path_cost(D, seq) -> float:
    """Cost of the stop sequence ``seq`` (indices into ``D``)."""
    seq = list(seq)
    return float(sum(D[a, b] for a, b in zip(seq[:-1], seq[1:])))


def held_karp(D):
    """The least-cost order of the waypoints ``1..k`` between stop 0 and stop ``k + 1`` on ``D``.

    Returns ``(order, cost)``, ``order`` a tuple of indices into ``D``.
    Held–Karp over subsets, vectorised per subset size.
    """
    n = D.shape[0]
    k = n - 2
    if k <= 0:
        return (), float(D[0, n - 1])
    W = D[1:-1, 1:-1]
    full = (1 << k) - 1
    dp = np.full((1 << k, k), math.inf)
    parent = np.full((1 << k, k), -1, dtype=np.int64)
    for j in range(k):
        dp[1 << j, j] = D[0, j + 1]
    masks = np.arange(1 << k)
    pop = np.array([bin(m).count("1") for m in range(1 << k)])
    for size in range(2, k + 1):
        layer = masks[pop == size]
        for j in range(k):
            sel = layer[(layer >> j) & 1 == 1]
            prev = sel ^ (1 << j)
            cand = dp[prev] + W[:, j][None, :]
            best = np.argmin(cand, axis=1)
            dp[sel, j] = cand[np.arange(len(sel)), best]
            parent[sel, j] = best
    ends = dp[full] + D[1:-1, n - 1]
    j = int(np.argmin(ends))
    cost = float(ends[j])
    order, mask = [], full
    while j >= 0:
        order.append(j + 1)
        nxt = int(parent[mask, j])
        mask ^= 1 << j
        j = nxt if mask else -1
    return tuple(reversed(order)), cost


def two_opt(D, order):
    """2-opt local search from ``order`` (indices of the waypoints in ``D``): ``(order, cost)``."""
    seq = np.array([0, *order, D.shape[0] - 1], dtype=np.int64)
    n = len(seq)
    while n > 3:
        fwd = D[seq[:-1], seq[1:]]
        bwd = D[seq[1:], seq[:-1]]
        pf = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(fwd), fwd, 1e300))])
        pb = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(bwd), bwd, 1e300))])
        best, bi, bj = 0.0, -1, -1
        for i in range(1, n - 2):          # reverse seq[i..j]
            j = np.arange(i + 1, n - 1)
            old = D[seq[i - 1], seq[i]] + D[seq[j], seq[j + 1]] + (pf[j] - pf[i])
            new = D[seq[i - 1], seq[j]] + D[seq[i], seq[j + 1]] + (pb[j] - pb[i])
            with np.errstate(invalid="ignore"):
                gain = np.where(np.isfinite(new), old - new, -math.inf)
            m = int(np.argmax(gain))
            if gain[m] > best + 1e-12 * (1.0 + abs(float(old[m]))):
                best, bi, bj = float(gain[m]), i, int(j[m])
        if bi < 0:
            break
        seq[bi:bj + 1] = seq[bi:bj + 1][::-1].copy()
    return tuple(int(v) for v in seq[1:-1]), path_cost(D, seq)


def order_waypoints(scenario, method="given", heuristic=None, *, worlds=DEFAULT_WORLDS, seed=0) -> WaypointOrder:
    """The order to fly the scenario's waypoints in, and its expected tour cost (module docstring).

    Parameters
    ----------
    scenario : Scenario
    method : {"given", "best"}
        ``"given"``: the scenario's order.  ``"best"``: the order of least
        expected tour cost, exact up to :data:`MAX_EXACT_WAYPOINTS` waypoints.
    heuristic : {None, "2opt"}
        Above :data:`MAX_EXACT_WAYPOINTS` waypoints, ``"best"`` needs it
        (``InvalidParameterError`` without); at or below, the exact order is
        used whatever it says.
    worlds : int
        Worlds enumerated (when the prior has at most that many) or drawn.
    seed : int
        Seeds the drawn worlds.

    Returns
    -------
    WaypointOrder
        Fly it with ``scenario.with_waypoints(result.order)``.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario
    >>> g = Graph.from_edges(4, [[0, 1], [1, 2], [2, 3]], [1.0, 1.0, 1.0])  # a line 0-1-2-3
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, waypoints=(2, 1))
    >>> order_waypoints(s).expected_cost
    5.0
    >>> best = order_waypoints(s, "best")
    >>> best.order, best.expected_cost, best.exact, s.with_waypoints(best.order).stops
    ((1, 2), 3.0, True, (0, 1, 2, 3))
    """
    if method not in METHODS:
        raise InvalidParameterError(f"order must be one of {METHODS}, got {method!r}")
    if heuristic is not None and heuristic not in HEURISTICS:
        raise InvalidParameterError(f"heuristic must be None or one of {HEURISTICS}, got {heuristic!r}")
    k = len(scenario.waypoints)
    if method == "best" and k > MAX_EXACT_WAYPOINTS and heuristic is None:
        raise InvalidParameterError(
            f"{k} waypoints are more than the exact order takes ({MAX_EXACT_WAYPOINTS}); keep the given order "
            f"or choose the 2-opt heuristic (heuristic='2opt')")
    D, n_worlds, enumerated = expected_distances(scenario, worlds=worlds, seed=seed)
    given = tuple(range(1, k + 1))
    given_cost = path_cost(D, (0, *given, k + 1))
    idx, cost, exact = given, given_cost, False
    if method == "best" and k >= 2:
        idx, cost = held_karp(D) if k <= MAX_EXACT_WAYPOINTS else two_opt(D, given)
        exact = k <= MAX_EXACT_WAYPOINTS
        if given_cost <= cost + TIE_RTOL * (1.0 + abs(cost)):       # ties keep the given order
            idx, cost = given, given_cost
    elif method == "best":
        exact = True
    stops = scenario.stops
    return WaypointOrder(tuple(stops[i] for i in idx), float(cost), method, exact, n_worlds, enumerated)
