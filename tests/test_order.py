"""Waypoint order: Held–Karp against brute force over permutations, the expected distances
against networkx over every world of the prior, 2-opt as a local optimum never worse than the
given order, and the refusals."""

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav.errors import GoalUnreachable, InvalidParameterError
from terrainnav.graph import Graph
from terrainnav.planning.order import (MAX_EXACT_WAYPOINTS, expected_distances, held_karp, order_waypoints,
                                       path_cost, two_opt)
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.visibility import Visibility

from test_tour import random_graph, random_tour, true_digraph


def brute_force(D):
    """Least path cost from stop 0 through every waypoint 1..k to stop k+1, over all k! orders."""
    k = D.shape[0] - 2
    best = math.inf
    for perm in itertools.permutations(range(1, k + 1)):
        best = min(best, path_cost(D, (0, *perm, k + 1)))
    return best


@settings(max_examples=60, deadline=None)
@given(k=st.integers(0, 7), seed=st.integers(0, 2 ** 31), holes=st.booleans())
def test_held_karp_is_brute_force(k, seed, holes):
    rng = np.random.default_rng(seed)
    D = rng.uniform(0.1, 10.0, (k + 2, k + 2))                    # asymmetric
    if holes:
        D[rng.random(D.shape) < 0.2] = math.inf                    # forbidden neighbours
    np.fill_diagonal(D, 0.0)
    order, cost = held_karp(D)
    want = brute_force(D)
    if math.isinf(want):
        assert math.isinf(cost)
        return
    assert sorted(order) == list(range(1, k + 1))
    assert cost == pytest.approx(want, rel=1e-12)
    assert path_cost(D, (0, *order, k + 1)) == pytest.approx(cost, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(k=st.integers(3, 7), seed=st.integers(0, 2 ** 31))
def test_two_opt_is_a_local_optimum_never_worse_than_the_start(k, seed):
    rng = np.random.default_rng(seed)
    D = rng.uniform(0.1, 10.0, (k + 2, k + 2))
    np.fill_diagonal(D, 0.0)
    start = tuple(rng.permutation(np.arange(1, k + 1)).tolist())
    order, cost = two_opt(D, start)
    assert sorted(order) == list(range(1, k + 1))
    assert cost <= path_cost(D, (0, *start, k + 1)) + 1e-9
    assert cost >= brute_force(D) - 1e-9
    seq = [0, *order, k + 1]
    for i in range(1, k + 1):                                      # no single reversal improves it
        for j in range(i + 1, k + 1):
            flipped = seq[:i] + seq[i:j + 1][::-1] + seq[j + 1:]
            assert path_cost(D, flipped) >= cost - 1e-9


# -- on scenarios, against networkx over every world -------------------------------
def random_scenario(seed, k):
    rng = np.random.default_rng(seed)
    g = random_graph(rng)
    obst = tuple(Obstacle(rng.choice(g.n_edges, size=int(rng.integers(1, 3)), replace=False),
                          float(rng.choice([0.2, 0.5, 0.7])))
                 for _ in range(int(rng.integers(0, 4))))
    start, goal = rng.choice(g.n_nodes, 2, replace=False).tolist()
    return Scenario(g, Visibility.incident_only(g), start, goal, obst,
                    waypoints=random_tour(rng, g.n_nodes, start, goal, k))


def oracle_distances(s):
    """``E[d_w(a, b) | every stop reaches every other]`` by networkx over every world."""
    stops = s.stops
    n = len(stops)
    total, mass = np.zeros((n, n)), 0.0
    for bits in itertools.product((0, 1), repeat=s.n_obstacles):
        w = math.prod(o.p if b else 1 - o.p for o, b in zip(s.obstacles, bits))
        if w == 0:
            continue
        G = true_digraph(s.graph, s.blocked_mask([i for i, b in enumerate(bits) if b]))
        d = np.zeros((n, n))
        try:
            for i, a in enumerate(stops[:-1]):
                for j, b in enumerate(stops):
                    d[i, j] = nx.dijkstra_path_length(G, a, b, weight="cost")
        except nx.NetworkXNoPath:
            continue
        total += w * d
        mass += w
    return None if mass == 0 else total / mass


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 31), k=st.integers(1, 6))
def test_best_order_minimises_the_expected_tour_cost(seed, k):
    s = random_scenario(seed, k)
    ref = oracle_distances(s)
    if ref is None:
        with pytest.raises(GoalUnreachable):
            order_waypoints(s, "best")
        return
    D, n_worlds, enumerated = expected_distances(s)
    assert enumerated
    finite = np.isfinite(D[:-1])
    np.testing.assert_allclose(D[:-1][finite], ref[:-1][finite], rtol=1e-9)
    nodes = np.array(s.stops)
    assert (~finite == ((nodes[:-1, None] == nodes[None, :]) & ~np.eye(len(nodes), dtype=bool)[:-1])).all()
    best = order_waypoints(s, "best")
    giv = order_waypoints(s, "given")
    assert giv.order == s.waypoints and not giv.exact
    assert best.exact and sorted(best.order) == sorted(s.waypoints)
    flown = s.with_waypoints(best.order)                           # never two equal stops side by side
    # the chosen order against every order of the waypoints, on the oracle's distances (a node's
    # distances are those of its first stop: stops on one node have the same rows and columns)
    def cost_of(order):
        st_ = (s.start, *order, s.goal)
        if any(a == b for a, b in zip(st_[:-1], st_[1:])):
            return math.inf
        idx = [s.stops.index(v) for v in st_]
        return sum(ref[a, b] for a, b in zip(idx[:-1], idx[1:]))
    want = min(cost_of(p) for p in set(itertools.permutations(s.waypoints)))
    assert best.expected_cost == pytest.approx(want, rel=1e-9)
    assert cost_of(flown.waypoints) == pytest.approx(want, rel=1e-9)
    assert giv.expected_cost == pytest.approx(cost_of(s.waypoints), rel=1e-9)
    assert best.expected_cost <= giv.expected_cost + 1e-9


def test_ties_keep_the_given_order_and_duplicates_stay_apart():
    # a star: every waypoint is one step from the hub 0, so every order costs the same
    g = Graph.from_edges(5, [[0, 1], [0, 2], [0, 3], [0, 4]], [1.0, 1.0, 1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 1, 4, waypoints=(3, 2))
    assert order_waypoints(s, "best").order == (3, 2)
    # a line 0-1-2-3-4: waypoints (3, 1, 3) must not become (1, 3, 3)
    g = Graph.from_edges(5, [[0, 1], [1, 2], [2, 3], [3, 4]], [1.0, 1.0, 1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 4, waypoints=(3, 1, 3))
    best = order_waypoints(s, "best")
    assert best.order == (3, 1, 3) and best.expected_cost == 8.0    # (1, 3, 3) would be cheaper, and refused


def test_many_waypoints_need_the_heuristic():
    n = 20
    g = Graph.from_edges(n, [[i, i + 1] for i in range(n - 1)], np.ones(n - 1))   # a line
    rng = np.random.default_rng(0)
    wps = tuple(int(v) for v in rng.permutation(np.arange(1, n - 1))[:MAX_EXACT_WAYPOINTS + 1])
    s = Scenario(g, Visibility.incident_only(g), 0, n - 1, waypoints=wps)
    with pytest.raises(InvalidParameterError, match=r"13 waypoints .* exact order takes \(12\).*2opt"):
        order_waypoints(s, "best")
    assert order_waypoints(s, "given").order == wps
    h = order_waypoints(s, "best", "2opt")
    assert not h.exact and sorted(h.order) == sorted(wps)
    assert h.expected_cost == pytest.approx(n - 1)                  # on a line 2-opt sorts the stops
    assert h.order == tuple(sorted(wps))
    with pytest.raises(InvalidParameterError, match="order must be one of"):
        order_waypoints(s, "random")
    with pytest.raises(InvalidParameterError, match="heuristic must be"):
        order_waypoints(s, "best", "3opt")
    small = s.with_waypoints(wps[:4])
    assert order_waypoints(small, "best", "2opt").exact              # the exact order whenever it fits


def test_drawn_worlds_when_the_prior_is_large():
    rng = np.random.default_rng(4)
    g = random_graph(rng)
    obst = tuple(Obstacle([e], 0.3) for e in range(min(8, g.n_edges)))
    s = Scenario(g, Visibility.incident_only(g), 0, g.n_nodes - 1, obst, waypoints=(1, 2))
    try:
        a = order_waypoints(s, "best", worlds=16, seed=3)
    except GoalUnreachable:
        pytest.skip("this graph's stops are cut off in every drawn world")
    assert not a.enumerated and a.worlds <= 16
    assert order_waypoints(s, "best", worlds=16, seed=3) == a       # seeded
    assert order_waypoints(s, "best", worlds=2 ** 8).enumerated


def test_a_stop_cut_off_in_every_world_is_refused():
    g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 1, (Obstacle([1], 1.0),), waypoints=(2,))
    with pytest.raises(GoalUnreachable, match="no world of the prior connects every stop"):
        order_waypoints(s, "best")
