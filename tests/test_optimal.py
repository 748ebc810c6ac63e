"""The Bayes-optimal agent against independent oracles.

- a brute-force expectimax over (node, set of consistent worlds), written from
  the definitions with networkx and plain recursion;
- every agent's exact expected cost over the feasible worlds (run_mission on
  each world, weighted by its conditional probability);
- the state limit, in the library and on the command line.
"""

from __future__ import annotations

import functools
import itertools
import math

import networkx as nx
import numpy as np
import pytest

from terrainnav.errors import InvalidParameterError
from terrainnav.graph import Graph
from terrainnav.mission import run_mission
from terrainnav.planning.agents import make_agent
from terrainnav.planning.optimal import OptimalAgent
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.visibility import Visibility


# -- instances --------------------------------------------------------------------
def grid_instance(seed, rows=3, cols=4, n_obstacles=3, n_views=4, overlap=True):
    """A small grid, asymmetric integer costs, a few nodes that see far, random obstacles."""
    rng = np.random.default_rng(seed)
    node = np.arange(rows * cols).reshape(rows, cols)
    e = [(node[r, c], node[r, c + 1]) for r in range(rows) for c in range(cols - 1)]
    e += [(node[r, c], node[r + 1, c]) for r in range(rows - 1) for c in range(cols)]
    e = np.array(e)
    g = Graph.from_edges(rows * cols, e, rng.integers(1, 5, len(e)).astype(float),
                         rng.integers(1, 5, len(e)).astype(float))
    return _dress(g, rng, 0, rows * cols - 1, n_obstacles, n_views, overlap)


def random_graph_instance(seed, n_nodes=10, n_obstacles=3, n_views=4):
    """A connected random graph (a spanning tree plus chords), random costs and views."""
    rng = np.random.default_rng(seed)
    edges = {(int(rng.integers(0, v)), v) for v in range(1, n_nodes)}
    while len(edges) < n_nodes + 4:
        u, v = sorted(rng.choice(n_nodes, 2, replace=False).tolist())
        edges.add((u, v))
    e = np.array(sorted(edges))
    g = Graph.from_edges(n_nodes, e, rng.uniform(0.5, 4, len(e)), rng.uniform(0.5, 4, len(e)))
    return _dress(g, rng, 0, n_nodes - 1, n_obstacles, n_views, overlap=False)


def _dress(g, rng, start, goal, n_obstacles, n_views, overlap):
    lists = [np.empty(0, np.int64)] * g.n_nodes
    for v in rng.choice(g.n_nodes, n_views, replace=False):
        lists[v] = rng.choice(g.n_edges, int(rng.integers(1, 7)), replace=False)
    if overlap:
        obs = [rng.choice(g.n_edges, int(rng.integers(1, 3)), replace=False) for _ in range(n_obstacles)]
    else:
        obs = np.array_split(rng.choice(g.n_edges, 2 * n_obstacles, replace=False), n_obstacles)
    obstacles = tuple(Obstacle(o, float(rng.uniform(0.15, 0.85))) for o in obs)
    return Scenario(g, Visibility.from_lists(g, lists), start, goal, obstacles)


# -- the oracles --------------------------------------------------------------------
def feasible_worlds(s):
    """(blocked obstacle tuple, conditional probability) of every world where start reaches goal."""
    p = s.probabilities
    out = []
    for bits in itertools.product([0, 1], repeat=s.n_obstacles):
        w = math.prod(q if x else 1 - q for q, x in zip(p, bits))
        blocked = tuple(i for i, x in enumerate(bits) if x)
        if w > 0 and connected(s, s.blocked_mask(blocked)):
            out.append((blocked, w))
    total = sum(w for _, w in out)
    return [(b, w / total) for b, w in out]


def connected(s, blocked_mask):
    G = nx.Graph()
    G.add_nodes_from(range(s.graph.n_nodes))
    G.add_edges_from(tuple(s.graph.edges[e]) for e in range(s.graph.n_edges) if not blocked_mask[e])
    return nx.has_path(G, s.start, s.goal)


def expectimax(s):
    """Brute force: min over moves, expectation over what each node shows, over every world set.

    A belief is the set of feasible worlds consistent with what has been
    seen; at a node the agent sees the status of the edges of ``vis(v)``;
    it may step over an edge open in every world of its belief.  The
    recursion counts steps left so that it ends (``3 * n_nodes`` steps are
    more than an optimal policy needs on these graphs).
    """
    worlds = feasible_worlds(s)
    masks = [s.blocked_mask(b) for b, _ in worlds]
    prob = [w for _, w in worlds]
    g = s.graph
    arcs = {u: [(int(g.indices[k]), float(g.cost[k]), int(g.edge_id[k])) for k in range(g.indptr[u], g.indptr[u + 1])]
            for u in range(g.n_nodes)}

    def split(v, belief):
        seen = s.visibility.row(v)
        groups = {}
        for i in belief:
            groups.setdefault(tuple(masks[i][seen]), []).append(i)
        return [frozenset(x) for x in groups.values()]

    @functools.lru_cache(maxsize=None)
    def after_view(v, belief, left):
        """Expected cost arriving at ``v`` with ``belief`` (before looking), ``left`` steps to go."""
        if v == s.goal:
            return 0.0
        total = sum(prob[i] for i in belief)
        return sum(sum(prob[i] for i in b) / total * decide(v, b, left) for b in split(v, belief))

    @functools.lru_cache(maxsize=None)
    def decide(v, belief, left):
        if left == 0:
            return math.inf
        best = math.inf
        for u, c, e in arcs[v]:
            if not any(masks[i][e] for i in belief):
                best = min(best, c + after_view(u, belief, left - 1))
        return best

    return after_view(s.start, frozenset(range(len(worlds))), 3 * g.n_nodes)


def expected_cost(s, spec_or_agent, worlds=None):
    """Exact expectation of an agent's realised cost over the feasible worlds; also the missions."""
    worlds = feasible_worlds(s) if worlds is None else worlds
    agent = make_agent(spec_or_agent, s) if isinstance(spec_or_agent, str) else spec_or_agent
    missions = [run_mission(s, b, agent, np.random.default_rng(7)) for b, _ in worlds]
    return sum(w * m.cost for (_, w), m in zip(worlds, missions)), missions


INSTANCES = [("grid", k) for k in range(12)] + [("graph", k) for k in range(12)]
#: 4 x 4 grids and 10-node graphs with four obstacles where RPP is measurably above optimal.
HARDER = [("grid", 6), ("grid", 19), ("grid", 32), ("graph", 48)]
HARDER_LIST = [("harder-" + k, s) for k, s in HARDER]


def instance(kind, seed, **kw):
    return grid_instance(seed, **kw) if kind == "grid" else random_graph_instance(seed, **kw)


def harder(kind, seed):
    return instance(kind, seed, n_obstacles=4, **({"rows": 4, "cols": 4} if kind == "grid" else {}))


# -- (a) equals brute force, and the missions realise it -------------------------------
@pytest.mark.parametrize("kind,seed", INSTANCES[::2])
def test_value_equals_brute_force_expectimax_and_the_missions(kind, seed):
    s = instance(kind, seed)
    agent = OptimalAgent(s)
    want = expectimax(s)
    assert agent.expected_cost == pytest.approx(want, rel=1e-9)
    got, missions = expected_cost(s, agent)
    assert got == pytest.approx(want, rel=1e-9)


def test_overlapping_obstacles_and_sure_ones_match_brute_force():
    s = grid_instance(5, n_obstacles=2, overlap=True)
    assert len(np.intersect1d(s.obstacles[0].edges, s.obstacles[1].edges)) == 1    # they share an edge
    extra = (Obstacle(s.obstacles[0].edges[:1], 1.0), Obstacle([int(s.graph.n_edges - 1)], 0.0))
    s = Scenario(s.graph, s.visibility, s.start, s.goal, s.obstacles + extra)
    if not feasible_worlds(s):
        pytest.skip("no feasible world")
    agent = OptimalAgent(s)
    assert agent.expected_cost == pytest.approx(expectimax(s), rel=1e-9)
    assert expected_cost(s, agent)[0] == pytest.approx(agent.expected_cost, rel=1e-9)


@pytest.mark.parametrize("kind,seed", INSTANCES[1::3] + HARDER_LIST)
def test_pruning_keeps_every_value_and_route(kind, seed):
    s = harder(kind[7:], seed) if kind.startswith("harder-") else instance(kind, seed, n_obstacles=4)
    full, pruned = OptimalAgent(s, prune=False), OptimalAgent(s)
    assert pruned.table.prune and not full.table.prune
    assert pruned.table.n_states <= full.table.n_states
    assert pruned.expected_cost == pytest.approx(full.expected_cost, rel=1e-12)
    worlds = feasible_worlds(s)
    assert expected_cost(s, pruned, worlds)[0] == pytest.approx(expected_cost(s, full, worlds)[0], rel=1e-12)


def test_pruning_on_the_plateau_map_keeps_the_value_with_fewer_states():
    from terrainnav.envs.plateau import plateau

    s = plateau(n_chokepoints=8)
    full, pruned = OptimalAgent(s, prune=False), OptimalAgent(s)
    assert pruned.table.n_states < full.table.n_states
    assert pruned.expected_cost == pytest.approx(full.expected_cost, rel=1e-12)


def test_toy_explores_exactly_when_it_pays():
    # S=0 -1- 1 -1- G=3 over the uncertain edge 1-3; the sure way 0-2-3 costs 2d.
    for d, p in ((2.5, 0.5), (1.5, 0.5), (2.5, 0.9)):
        g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, d, d])
        e13 = int(g.edge_id[g.slots([1], [3])][0])
        s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([e13], p),))
        explore = (1 - p) * 2 + p * (2 + 2 * d)
        assert OptimalAgent(s).expected_cost == pytest.approx(min(explore, 2 * d))


# -- (b) a lower bound on every deterministic agent ------------------------------------
AGENTS = ("sp", "lambda=1", "lambda=3", "rpp")


@pytest.mark.parametrize("kind,seed", INSTANCES + HARDER_LIST)
def test_no_deterministic_agent_beats_optimal_in_expectation(kind, seed):
    if kind.startswith("harder-"):
        s = harder(kind[7:], seed)
    else:
        s = instance(kind, seed, n_obstacles=4) if seed % 3 == 0 else instance(kind, seed)
    worlds = feasible_worlds(s)
    opt, _ = expected_cost(s, "optimal", worlds)
    assert opt == pytest.approx(make_agent("optimal", s).expected_cost, rel=1e-9)
    for spec in AGENTS:
        cost, missions = expected_cost(s, spec, worlds)
        assert all(m.reached for m in missions), spec
        assert cost >= opt - 1e-9 * (1 + opt), spec


def test_the_bound_is_not_vacuous():
    """On these instances RPP, the strongest of the others here, is strictly above optimal."""
    for kind, seed in HARDER:
        s = harder(kind, seed)
        worlds = feasible_worlds(s)
        assert expected_cost(s, "rpp", worlds)[0] > expected_cost(s, "optimal", worlds)[0] + 1e-6


# -- (c) reaches the goal, never crosses a blockage, never beats the clairvoyant ------
@pytest.mark.parametrize("kind,seed", INSTANCES[1::4])
def test_reaches_the_goal_in_every_feasible_world(kind, seed):
    s = instance(kind, seed, n_obstacles=4)
    agent = make_agent("optimal", s)
    for blocked, _ in feasible_worlds(s):
        m = run_mission(s, blocked, agent, np.random.default_rng(0))     # raises on a blocked step
        assert m.reached and m.status == "reached"
        assert m.cost >= m.true_cost - 1e-9
        walked = set(s.graph.path_edges(m.path).tolist())
        assert not walked & set(np.flatnonzero(s.blocked_mask(blocked)).tolist())
        assert m.plans[0].info["expected"] >= 0


def test_an_infeasible_world_falls_back_to_what_is_known():
    s = grid_instance(2, n_obstacles=3)
    agent = make_agent("optimal", s)
    every = tuple(range(s.n_obstacles))
    m = run_mission(s, every, agent, np.random.default_rng(0))
    assert m.reached == m.connected


def test_a_leg_to_another_target_gets_its_own_table():
    s = grid_instance(3, n_obstacles=2)
    agent = make_agent("optimal", s)
    agent.begin(s, np.random.default_rng(0))
    from terrainnav.planning.base import Knowledge

    k = Knowledge(s, s.start, np.ones(s.graph.n_edges, bool), np.zeros(s.graph.n_edges, bool), goal=4)
    plan = agent.plan(k)
    assert plan is not None and plan.path[0] == s.start and "rooted_ms" in plan.info


def test_interest_is_the_obstacle_edges_only():
    s = grid_instance(1)
    agent = make_agent("optimal", s)
    agent.begin(s, np.random.default_rng(0))
    assert np.array_equal(agent.interest(), s.obstacle_mask())


# -- (d) the state limit -----------------------------------------------------------
def test_over_the_state_limit_is_refused_with_the_count_and_the_limit():
    s = grid_instance(4, n_obstacles=3)
    n = OptimalAgent(s).table.n_states
    assert n > 2
    with pytest.raises(InvalidParameterError, match=r"more than 2 knowledge states .*max_states=2"):
        make_agent("optimal:max_states=2", s)
    assert OptimalAgent(s, max_states=n).table.n_states == n
    with pytest.raises(InvalidParameterError, match="max_states"):
        OptimalAgent(s, max_states=0)
    with pytest.raises(InvalidParameterError, match="needs the scenario"):
        make_agent("optimal")
    with pytest.raises(InvalidParameterError, match="optimal"):
        make_agent("optimal:bogus=1", s)


def test_cli_over_the_limit_exits_2_with_one_line_and_no_file(cli_runner, tmp_path):
    from terrainnav.cli.main import cli

    s = grid_instance(4, n_obstacles=3)
    path = tmp_path / "s.json"
    s.save(path)
    out = tmp_path / "trials.csv"
    r = cli_runner.invoke(cli, ["simulate", str(path), "--agents", "sp,optimal:max_states=2", "--trials", "3",
                                "-o", str(out)])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "max_states=2" in lines[0] and "knowledge states" in lines[0]
    assert not out.exists()
    r = cli_runner.invoke(cli, ["simulate", str(path), "--agents", "sp,optimal", "--trials", "3", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "optimal" in out.read_text()


def test_a_max_states_over_the_memory_limit_is_refused_before_any_table():
    from terrainnav._validation import set_memory_limit
    from terrainnav.errors import BudgetExceeded
    from terrainnav.planning.optimal import check_max_states

    set_memory_limit(2 ** 30)
    try:
        assert check_max_states(1_000_000) == 1_000_000
        with pytest.raises(BudgetExceeded, match="max_states=1,000,000,000 needs about 37.3 GiB"):
            check_max_states(10 ** 9)
    finally:
        set_memory_limit(None)
