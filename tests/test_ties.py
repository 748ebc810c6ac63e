"""ties=index|random: random tie-breaks are uniform over the equal-cost shortest paths, seeded, and
lambda = 0 walks the SP agent's missions under either rule."""

import collections

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav.errors import InvalidParameterError
from terrainnav.graph import Graph
from terrainnav.mission import run_mission
from terrainnav.planning.agents import RewardAgent, ShortestPathAgent, make_agent
from terrainnav.planning.sampling import short_diverse_paths, shortest_path
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.visibility import Visibility


def flat_grid(h, w, diagonal=False):
    """An h x w grid of unit moves (and sqrt(2) diagonals): many equal-cost shortest paths."""
    edges, cost = [], []
    for r in range(h):
        for c in range(w):
            u = r * w + c
            for dr, dc in ((0, 1), (1, 0)) + (((1, 1), (1, -1)) if diagonal else ()):
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w:
                    edges.append((u, rr * w + cc))
                    cost.append(float(np.hypot(dr, dc)))
    return Graph.from_edges(h * w, edges, cost)


def nx_graph(g, mask=None):
    """The graph for networkx, ``exact`` weights in integer micro-units (1 and sqrt(2) moves), whose sums
    tie exactly where the float costs tie up to rounding."""
    G = nx.DiGraph()
    for k in range(g.n_arcs):
        if mask is None or mask[g.edge_id[k]]:
            G.add_edge(int(g.tails[k]), int(g.indices[k]), weight=float(g.cost[k]),
                       exact=int(round(float(g.cost[k]) * 1e6)))
    return G


def test_random_ties_are_uniform_over_all_shortest_paths():
    g = flat_grid(3, 4)                       # corner to corner: C(5, 2) = 10 shortest paths
    oracle = {tuple(p) for p in nx.all_shortest_paths(nx_graph(g), 0, 11, weight="weight")}
    assert len(oracle) == 10
    n = 4000
    counts = collections.Counter()
    for seed in range(n):
        p, c = shortest_path(g, 0, 11, ties="random", seed=seed)
        assert c == 5.0 and g.path_cost(p) == 5.0
        counts[tuple(p.tolist())] += 1
    assert set(counts) == oracle
    expected = n / len(oracle)
    chi2 = sum((k - expected) ** 2 / expected for k in counts.values())
    assert chi2 < 40                          # 9 degrees of freedom: P(chi2 > 40) < 1e-5


def test_random_ties_seeded_and_different_paths_of_the_shortest_cost():
    g = flat_grid(7, 7, diagonal=True)
    mask = np.ones(g.n_edges, bool)
    mask[np.random.default_rng(3).choice(g.n_edges, 6, replace=False)] = False
    G = nx_graph(g, mask)
    goal = 6 * 7 + 3                          # 3 diagonal and 3 straight moves: up to 20 shortest paths
    best = nx.shortest_path_length(G, 0, goal, weight="weight")
    oracle = {tuple(p) for p in nx.all_shortest_paths(G, 0, goal, weight="exact")}
    assert len(oracle) >= 10
    paths = set()
    for seed in range(30):
        p, c = shortest_path(g, 0, goal, open_mask=mask, ties="random", seed=seed)
        again, _ = shortest_path(g, 0, goal, open_mask=mask, ties="random", seed=seed)
        np.testing.assert_array_equal(p, again)
        assert c == pytest.approx(best, rel=1e-12) and g.path_cost(p) == pytest.approx(best, rel=1e-12)
        assert mask[g.path_edges(p)].all()
        paths.add(tuple(p.tolist()))
    assert paths <= oracle and len(paths) >= 8
    index, c0 = shortest_path(g, 0, goal, open_mask=mask)
    assert c0 == pytest.approx(best, rel=1e-12)


def test_random_ties_need_a_seed_and_a_known_rule():
    g = flat_grid(2, 2)
    with pytest.raises(InvalidParameterError, match="seed"):
        shortest_path(g, 0, 3, ties="random")
    with pytest.raises(InvalidParameterError, match="ties"):
        shortest_path(g, 0, 3, ties="first")
    assert shortest_path(g, 0, 2, open_mask=np.zeros(g.n_edges, bool), ties="random", seed=1)[0] is None


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 31), h=st.integers(3, 6), w=st.integers(3, 6), diagonal=st.booleans(),
       heuristic=st.booleans())
def test_random_tie_tree_records_are_shortest_paths_of_their_graphs(seed, h, w, diagonal, heuristic):
    g = flat_grid(h, w, diagonal)
    goal = g.n_nodes - 1
    t = short_diverse_paths(g, 0, goal, n=3, r=2, m=0, rng=np.random.default_rng(seed), ties="random",
                            tie_seed=seed, heuristic=heuristic)
    root, c0 = shortest_path(g, 0, goal, ties="random", seed=seed)
    np.testing.assert_array_equal(t.path(0), root)
    for i in range(1, len(t)):
        mask = np.ones(g.n_edges, bool)
        mask[t.removed_edges(i)] = False
        G = nx_graph(g, mask)
        p = t.path(i)
        if p is None:
            assert not nx.has_path(G, 0, goal)
            continue
        best = nx.shortest_path_length(G, 0, goal, weight="weight")
        assert mask[g.path_edges(p)].all()
        assert g.path_cost(p) == pytest.approx(best, rel=1e-9) and t.cost[i] == pytest.approx(best, rel=1e-9)
    a = short_diverse_paths(g, 0, goal, n=3, r=2, m=0, rng=np.random.default_rng(seed), ties="random")
    b = short_diverse_paths(g, 0, goal, n=3, r=2, m=0, rng=np.random.default_rng(seed), ties="random")
    np.testing.assert_array_equal(a.nodes, b.nodes)


def grid_scenario(seed, h, w, k, diagonal=True):
    g = flat_grid(h, w, diagonal)
    rng = np.random.default_rng(seed)
    obs = tuple(Obstacle(rng.choice(g.n_edges, 3, replace=False), 0.5) for _ in range(k))
    vis = Visibility.incident_only(g)
    return Scenario(g, vis, 0, g.n_nodes - 1, obs)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31), h=st.integers(3, 6), w=st.integers(3, 6), k=st.integers(0, 4),
       data=st.data())
def test_lambda_zero_is_sp_trial_by_trial_under_random_ties(seed, h, w, k, data):
    s = grid_scenario(seed, h, w, k)
    real = tuple(i for i in range(s.n_obstacles) if data.draw(st.booleans()))
    sp = run_mission(s, real, ShortestPathAgent("random"), np.random.default_rng(seed))
    zero = run_mission(s, real, RewardAgent(0.0, n=3, r=2, ties="random"), np.random.default_rng(seed))
    np.testing.assert_array_equal(zero.path, sp.path)
    assert (zero.cost, zero.replans) == (sp.cost, sp.replans)
    again = run_mission(s, real, ShortestPathAgent("random"), np.random.default_rng(seed))
    np.testing.assert_array_equal(again.path, sp.path)
    if sp.connected:
        assert sp.reached and sp.cost >= sp.true_cost - 1e-9


def test_random_ties_change_the_walk_with_the_seed():
    s = grid_scenario(0, 8, 8, 0, diagonal=False)
    walks = {tuple(run_mission(s, [], make_agent("sp:ties=random"), np.random.default_rng(i)).path.tolist())
             for i in range(10)}
    assert len(walks) > 5
    fixed = {tuple(run_mission(s, [], make_agent("sp"), np.random.default_rng(i)).path.tolist()) for i in range(3)}
    assert len(fixed) == 1


def test_agent_specs_take_the_tie_rule():
    assert make_agent("sp:ties=random").ties == "random"
    assert make_agent("sp").ties == "index"
    assert make_agent("lambda=3:ties=random").ties == "random"
    for bad in ("sp:ties=first", "lambda=3:ties=1", "sp:n=3"):
        with pytest.raises(InvalidParameterError):
            make_agent(bad)
