"""Agents: the hand-checkable toy (two corridors, a chokepoint, a vantage hill), λ=0 ≡ SP, make_agent.

The toy (all costs symmetric)::

    corridor A:  S=0 -1- a=1 -1- c=2 -1- d=3 -1- G=4      (c-d is the chokepoint)
    hill:        S=0 -1.25- V=5 -1.25- c=2
    corridor B:  S=0 -2- 6 -2- 7 -2- G=4

V sees the chokepoint c-d and corridor B's edges 6-7, 7-G.  With n=4, r=1,
m=0, obstacle="touching" the tree from S is fixed: the root A (cost 4) and
one child per centre 1, 2, 3: the hill path 0-5-2-3-4 (4.5), and B twice
(6).  By hand (paper normalisation, weights 1/2 at depth 0 and 1/8 at
depth 1): U(0-1) = U(1-2) = 1/2, U(2-3) = U(3-4) = 5/8, U(0-5) = U(5-2) =
1/8, U(0-6) = U(6-7) = U(7-4) = 1/4.  Observation rewards from S: A 2.75,
hill 3.25, B 1.375.  So R(hill) > R(A) exactly when 3.25λ - 4.5 > 2.75λ - 4,
i.e. λ > 1; B never wins.
"""

import numpy as np
import pytest

from terrainnav.errors import BudgetExceeded, InvalidParameterError
from terrainnav.graph import Graph
from terrainnav.mission import run_mission
from terrainnav.planning.agents import RewardAgent, ShortestPathAgent, make_agent, parse_agents
from terrainnav.planning.base import Knowledge
from terrainnav.planning.utility import AUTHORS_CODE, PAPER_DEFAULTS
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.visibility import Visibility

EDGES = [(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0), (0, 5, 1.25), (5, 2, 1.25),
         (0, 6, 2.0), (6, 7, 2.0), (7, 4, 2.0)]


def eid(g, u, v):
    return int(g.edge_id[g.slots(u, v)])


@pytest.fixture
def toy():
    g = Graph.from_edges(8, [e[:2] for e in EDGES], [e[2] for e in EDGES])
    lists = [[] for _ in range(8)]
    lists[5] = [eid(g, 2, 3), eid(g, 6, 7), eid(g, 7, 4)]
    vis = Visibility.from_lists(g, lists)
    return Scenario(g, vis, 0, 4, (Obstacle([eid(g, 2, 3)], 0.5),), name="toy")


def toy_agent(lam):
    return RewardAgent(lam, n=4, r=1, m=0, obstacle="touching")


def test_toy_utility_by_hand(toy):
    g = toy.graph
    a = toy_agent(1.0)
    a.begin(toy, np.random.default_rng(0))
    want = {(0, 1): .5, (1, 2): .5, (2, 3): .625, (3, 4): .625, (0, 5): .125, (2, 5): .125,
            (0, 6): .25, (6, 7): .25, (4, 7): .25}
    for (u, v), w in want.items():
        assert a.utility[eid(g, u, v)] == w


@pytest.mark.parametrize("lam, detour", [(0.0, False), (0.5, False), (0.99, False), (1.0, False),
                                         (1.01, True), (2.0, True), (10.0, True)])
def test_toy_detours_exactly_when_lambda_makes_the_look_worth_it(toy, lam, detour):
    a = toy_agent(lam)
    a.begin(toy, np.random.default_rng(1))
    plan = a.plan(Knowledge(toy, 0, np.ones(toy.graph.n_edges, bool), np.zeros(toy.graph.n_edges, bool)))
    assert plan.path.tolist() == ([0, 5, 2, 3, 4] if detour else [0, 1, 2, 3, 4])
    assert plan.obs_reward == (3.25 if detour else 2.75) or lam == 0
    assert plan.reward == pytest.approx(lam * plan.obs_reward - plan.cost)


def test_toy_missions(toy):
    rng = np.random.default_rng
    sp_blocked = run_mission(toy, [0], ShortestPathAgent(), rng(0))
    assert sp_blocked.path.tolist() == [0, 1, 2, 1, 0, 6, 7, 4]
    assert sp_blocked.cost == 10.0 and sp_blocked.replans == 1 and sp_blocked.vantage_points == []
    look_blocked = run_mission(toy, [0], toy_agent(2.0), rng(0))
    assert look_blocked.path.tolist() == [0, 5, 0, 6, 7, 4]
    assert look_blocked.cost == 8.5 and look_blocked.vantage_points == [5]
    assert look_blocked.true_cost == 6.0 and look_blocked.connected
    look_open = run_mission(toy, [], toy_agent(2.0), rng(0))
    assert look_open.cost == 4.5 and look_open.replans == 0
    assert run_mission(toy, [], ShortestPathAgent(), rng(0)).cost == 4.0
    for lam in (0.0, 0.5, 1.0):
        m = run_mission(toy, [0], toy_agent(lam), rng(0))
        assert m.path.tolist() == sp_blocked.path.tolist() and m.cost == 10.0


def test_unreachable_goal_gives_no_plan(toy):
    g = toy.graph
    mask = np.ones(g.n_edges, bool)
    mask[[eid(g, 3, 4), eid(g, 7, 4)]] = False
    k = Knowledge(toy, 0, mask, np.zeros(g.n_edges, bool))
    for agent in (ShortestPathAgent(), toy_agent(2.0)):
        agent.begin(toy, np.random.default_rng(0))
        assert agent.plan(k) is None


def test_presets_and_options():
    a = RewardAgent(3, preset="code")
    assert (a.obstacle, a.keep_duplicates, a.normalization) == tuple(AUTHORS_CODE[k] for k in
                                                                      ("obstacle", "keep_duplicates", "normalization"))
    b = RewardAgent(3)
    assert (b.obstacle, b.keep_duplicates, b.normalization) == tuple(PAPER_DEFAULTS[k] for k in
                                                                      ("obstacle", "keep_duplicates", "normalization"))
    assert RewardAgent(3, preset="code", obstacle="between").obstacle == "between"
    assert b.name == "lambda=3" and RewardAgent(0.5).name == "lambda=0.5"


@pytest.mark.parametrize("kw, match", [
    (dict(lam=-1), "lambda must be finite and >= 0"),
    (dict(lam=float("nan")), "lambda must be finite"),
    (dict(lam=float("inf")), "lambda must be finite"),
    (dict(lam=1, n=0), "n .* must be >= 1"),
    (dict(lam=1, r=0), "r .* must be >= 1"),
    (dict(lam=1, m=-1), "m .* must be >= 0"),
    (dict(lam=1, preset="mine"), "preset must be one of"),
    (dict(lam=1, n=20, r=5), "holds up to .* paths"),
])
def test_reward_agent_bad_input(kw, match):
    with pytest.raises(BudgetExceeded if "paths" in match else InvalidParameterError, match=match):
        RewardAgent(**kw)


def test_make_agent(toy):
    assert isinstance(make_agent("sp"), ShortestPathAgent) and make_agent("sp").name == "sp"
    a = make_agent("lambda=3:preset=code:n=2", toy)
    assert a.name == "lambda=3:preset=code:n=2" and a.lam == 3.0 and a.n == 2 and a.obstacle == "touching"
    assert parse_agents("sp, lambda=1,lambda=3") == ["sp", "lambda=1", "lambda=3"]
    for bad, match in [("walker", "unknown agent"), ("lambda=x", "lambda must be a number"),
                       ("lambda=-2", "lambda must be finite"), ("lambda=1:q", "key=value"),
                       ("lambda=1:bogus=3", "bogus"), ("sp:n=3", "one option"), ("", "non-empty")]:
        with pytest.raises(InvalidParameterError, match=match):
            make_agent(bad, toy)
    with pytest.raises(InvalidParameterError, match="listed twice"):
        parse_agents("sp,sp")


def test_rpp_through_make_agent_flies_a_mission(toy):
    agent = make_agent("rpp", toy)
    assert agent.name == "rpp"
    m = run_mission(toy, [0], agent, np.random.default_rng(0))
    assert m.reached and m.cost >= m.true_cost
    with pytest.raises(InvalidParameterError, match="needs the scenario"):
        make_agent("rpp")
