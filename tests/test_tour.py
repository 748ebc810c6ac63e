"""Missions through waypoints: the planner's invariants on small random graphs and maps, with
networkx (shortest paths on the true graph, arc by arc) as the independent oracle of tour costs
and connectivity, and a spy that checks the memory a mission carries from leg to leg."""

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav.errors import GoalUnreachable, InvalidParameterError
from terrainnav.graph import Graph, grid_graph
from terrainnav.mission import MissionStatus, run_mission
from terrainnav.planning.agents import RewardAgent, ShortestPathAgent, make_agent
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.terrain import Terrain
from terrainnav.tour import plan_tour, shortest_tour
from terrainnav.visibility import Visibility


# -- random scenarios with waypoints ------------------------------------------------
def random_graph(rng):
    """A random connected-or-not sparse graph (a random tree plus a few chords), asymmetric costs."""
    n = int(rng.integers(5, 14))
    pairs = {(int(rng.integers(0, v)), v) for v in range(1, n) if rng.random() < 0.9}
    while len(pairs) < n + 3:
        u, v = sorted(rng.choice(n, 2, replace=False).tolist())
        pairs.add((u, v))
    pairs = sorted(pairs)
    a, b = rng.uniform(0.5, 3.0, len(pairs)), rng.uniform(0.5, 3.0, len(pairs))
    return Graph.from_edges(n, pairs, a, b)


def random_map(rng):
    h, w = int(rng.integers(2, 5)), int(rng.integers(3, 6))
    z = rng.random((h, w)) * 30
    z[rng.random((h, w)) < 0.15] = np.nan
    z[0, 0], z[-1, -1] = 0.0, 30.0
    return grid_graph(Terrain.from_array(z, height_range=(0, 10)), 4)


def random_tour(rng, n, start, goal, k):
    out = []
    for v in rng.integers(0, n, k).tolist():
        if v != (out[-1] if out else start):
            out.append(v)
    if out and out[-1] == goal:
        out.pop()
    return tuple(out)


def random_scenario(seed):
    rng = np.random.default_rng(seed)
    g = random_graph(rng) if rng.random() < 0.6 else random_map(rng)
    if g.n_edges == 0 or g.n_nodes < 3:
        g = random_graph(rng)
    lists = [rng.choice(g.n_edges, size=int(rng.integers(0, min(6, g.n_edges) + 1)), replace=False)
             for _ in range(g.n_nodes)]
    obst = tuple(Obstacle(rng.choice(g.n_edges, size=min(int(rng.integers(1, 3)), g.n_edges), replace=False), 0.5)
                 for _ in range(int(rng.integers(0, 4))))
    start, goal = rng.choice(g.n_nodes, 2, replace=False).tolist()
    wps = random_tour(rng, g.n_nodes, start, goal, int(rng.integers(1, 5)))
    return Scenario(g, Visibility.from_lists(g, lists), start, goal, obst, waypoints=wps)


def true_digraph(g, blocked_mask):
    """The true graph, arc by arc, from the CSR arrays (not from terrainnav's searches)."""
    G = nx.DiGraph()
    G.add_nodes_from(range(g.n_nodes))
    tails = np.repeat(np.arange(g.n_nodes), np.diff(g.indptr))
    for u, v, c, e in zip(tails, g.indices, g.cost, g.edge_id):
        if not blocked_mask[e]:
            G.add_edge(int(u), int(v), cost=float(c))
    return G


def oracle_legs(G, stops):
    """Per leg the networkx shortest cost (``inf`` when not connected)."""
    out = []
    for a, b in zip(stops[:-1], stops[1:]):
        try:
            out.append(nx.dijkstra_path_length(G, a, b, weight="cost"))
        except nx.NetworkXNoPath:
            out.append(float("inf"))
    return out


AGENTS = ("sp", "lambda=0:n=3:r=2", "lambda=1:n=3:r=2", "lambda=3:n=3:r=2", "lambda=3:n=3:r=2:utility=tour")


def check_tour(s, m, blocked_mask, legs):
    """Every invariant of one mission against the oracle's per-leg costs ``legs``."""
    g, stops = s.graph, s.stops
    last = len(stops) - 2
    assert m.path[0] == s.start and m.steps == len(m.path) - 1
    if len(m.path) > 1:
        assert not blocked_mask[g.path_edges(m.path)].any()          # never over a blocked edge
        assert m.cost == pytest.approx(g.path_cost(m.path), rel=1e-12)
    # waypoints passed in order, each at the step recorded
    ws = m.waypoint_steps
    assert m.waypoints == s.waypoints and len(ws) <= len(s.waypoints)
    assert all(a < b for a, b in zip(ws[:-1], ws[1:]))
    assert [int(m.path[i]) for i in ws] == list(s.waypoints[:len(ws)])
    pieces = m.legs()
    assert len(pieces) == len(ws) + 1
    np.testing.assert_array_equal(np.concatenate([pieces[0], *(p[1:] for p in pieces[1:])]), m.path)
    for i, p in enumerate(pieces):
        assert p[0] == stops[i]
    # the oracle: true tour cost, connectivity, and where the mission must end
    broken = [i for i, c in enumerate(legs) if not np.isfinite(c)]
    assert m.connected == (not broken)
    if not broken:
        assert m.true_cost == pytest.approx(sum(legs), rel=1e-9)
        assert m.reached and m.status == MissionStatus.REACHED and len(ws) == len(s.waypoints)
        assert m.path[-1] == s.goal and pieces[-1][-1] == s.goal
        assert m.cost >= m.true_cost - 1e-9                             # no realised cost below the true tour
    else:
        j = broken[0]           # the agent reaches every stop before the first broken leg, and stops there
        assert not m.reached and m.true_cost == float("inf") and len(ws) == j
        assert m.status == (MissionStatus.WAYPOINT_CUT_OFF if j < last else MissionStatus.CUT_OFF)
    # replans counts every plan after the first, over all legs, the one that found no way included
    failed = m.status in (MissionStatus.CUT_OFF, MissionStatus.WAYPOINT_CUT_OFF) and m.intended
    assert m.replans == max(0, len(m.intended) - 1 + bool(failed)) and len(m.plans) == len(m.intended)
    for step, p in m.intended:
        assert p[0] == m.path[step]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 31), data=st.data())
def test_tour_invariants_and_lambda_zero_is_sp(seed, data):
    s = random_scenario(seed)
    real = tuple(i for i in range(s.n_obstacles) if data.draw(st.booleans()))
    blocked = s.blocked_mask(real)
    legs = oracle_legs(true_digraph(s.graph, blocked), s.stops)
    rng_seed = data.draw(st.integers(0, 2 ** 31))
    ms = {a: run_mission(s, real, make_agent(a), np.random.default_rng(rng_seed)) for a in AGENTS}
    for m in ms.values():
        check_tour(s, m, blocked, legs)
    sp, zero = ms["sp"], ms["lambda=0:n=3:r=2"]
    np.testing.assert_array_equal(zero.path, sp.path)               # lambda = 0 is SP, trial by trial
    assert (zero.cost, zero.replans, zero.status, zero.waypoint_steps) == \
        (sp.cost, sp.replans, sp.status, sp.waypoint_steps)


def test_a_blockage_seen_on_one_leg_is_known_on_the_next():
    # 0 -1- 1 -1- 2 ; the goal 3 hangs off 1 (cost 1) or off 2 (cost 5).  Going 0 -> 2 (the waypoint),
    # node 1 sees the blocked edge 1-3; the leg 2 -> 3 must then be planned around it from the start.
    g = Graph.from_edges(4, [[0, 1], [1, 2], [1, 3], [2, 3]], [1.0, 1.0, 1.0, 5.0])
    e13 = int(g.edge_id[g.slots(1, 3)])
    lists = [[], [e13], [], []]
    s = Scenario(g, Visibility.from_lists(g, lists), 0, 3, (Obstacle([e13], 0.5),), waypoints=(2,))
    m = run_mission(s, [0], ShortestPathAgent(), np.random.default_rng(0))
    assert m.path.tolist() == [0, 1, 2, 3] and m.waypoint_steps == (2,)
    assert m.replans == 1                                             # the leg's plan, no replan for 1-3
    assert m.intended[1][1].tolist() == [2, 3]
    assert m.observed_blocked.tolist() == [e13]


class Spy(RewardAgent):
    """A reward agent that records what it knows at every plan, and its interest then."""

    def begin(self, scenario, rng):
        super().begin(scenario, rng)
        self.seen = []

    def plan(self, knowledge):
        self.seen.append((knowledge.leg, knowledge.target, list(knowledge.walked), knowledge.observed.copy(),
                          knowledge.open_mask.copy(), None if self.interest() is None else self.interest().copy()))
        return super().plan(knowledge)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31), tour=st.booleans())
def test_the_observed_indicator_carries_across_legs(seed, tour):
    """At every plan, on the edges the agent reads, ``observed`` is exactly what some walked node sees
    (leg after leg, also for edges that became interesting only on a later leg)."""
    s = random_scenario(seed)
    real = tuple(range(0, s.n_obstacles, 2))
    blocked = s.blocked_mask(real)
    agent = Spy(3.0, n=3, r=2, utility="tour" if tour else "leg")
    m = run_mission(s, real, agent, np.random.default_rng(seed))
    watched_always = s.obstacle_mask() | blocked
    for k, (leg, target, walked, observed, open_mask, interest) in enumerate(agent.seen):
        assert target == s.stops[leg + 1]
        sees = np.zeros(s.graph.n_edges, bool)
        for v in set(walked) if k else ():           # the first plan comes before the first look
            sees[s.visibility.row(v)] = True
        read = watched_always | (np.ones_like(sees) if interest is None else interest)
        np.testing.assert_array_equal(observed[read], sees[read])
        np.testing.assert_array_equal(open_mask, ~(sees & blocked))     # blockages seen stay known
    assert len(agent.seen) == m.replans + 1


def test_an_unreachable_waypoint_ends_the_mission_with_its_status():
    # 0 - 1 - 2 and the waypoint 3 hangs off 1 by one edge, which is blocked
    g = Graph.from_edges(4, [[0, 1], [1, 2], [1, 3]], [1.0, 1.0, 1.0])
    e13 = int(g.edge_id[g.slots(1, 3)])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, (Obstacle([e13], 0.5),), waypoints=(3,))
    for spec in AGENTS:
        m = run_mission(s, [0], make_agent(spec), np.random.default_rng(1))
        assert m.status == "waypoint-cut-off" and not m.reached and not m.connected
        assert m.path.tolist() == [0, 1] and m.waypoint_steps == () and m.true_cost == float("inf")


def test_the_step_limit_scales_with_the_legs():
    g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, waypoints=(1, 0, 1))
    m = run_mission(s, [], ShortestPathAgent(), np.random.default_rng(0))
    assert m.reached and m.path.tolist() == [0, 1, 0, 1, 2] and m.waypoint_steps == (1, 2, 3)
    m = run_mission(s, [], ShortestPathAgent(), np.random.default_rng(0), max_steps=2)
    assert m.status == "step-limit" and m.waypoint_steps == (1, 2)


def test_a_waypoint_may_be_the_goal_or_the_start_between_other_stops():
    g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 2.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, waypoints=(2, 0))
    m = run_mission(s, [], ShortestPathAgent(), np.random.default_rng(0))
    assert m.path.tolist() == [0, 1, 2, 1, 0, 1, 2] and m.waypoint_steps == (2, 4)
    assert m.cost == m.true_cost == 9.0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 31))
def test_plan_tour_and_shortest_tour_match_networkx(seed):
    s = random_scenario(seed)
    legs = oracle_legs(true_digraph(s.graph, np.zeros(s.graph.n_edges, bool)), s.stops)
    paths, cost = shortest_tour(s.graph, s.stops)
    if not all(np.isfinite(legs)):
        assert cost == float("inf") and any(p is None for p in paths)
        with pytest.raises(GoalUnreachable):
            plan_tour(s, ShortestPathAgent(), np.random.default_rng(0))
        return
    assert cost == pytest.approx(sum(legs), rel=1e-9)
    t = plan_tour(s, ShortestPathAgent(), np.random.default_rng(0))
    assert t.cost == pytest.approx(sum(legs), rel=1e-9) and len(t.legs) == s.n_legs
    assert t.path[0] == s.start and t.path[-1] == s.goal
    assert s.graph.path_cost(t.path) == pytest.approx(t.cost, rel=1e-9)
    for p, a, b in zip(t.legs, s.stops[:-1], s.stops[1:]):
        assert p.path[0] == a and p.path[-1] == b
    look = plan_tour(s, RewardAgent(3.0, n=3, r=2), np.random.default_rng(0))   # before any observation
    assert look.path[0] == s.start and look.path[-1] == s.goal and look.cost >= t.cost - 1e-9


def test_rpp_refuses_waypoints_and_names_why():
    g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, (Obstacle([0], 0.5),), waypoints=(1,))
    with pytest.raises(InvalidParameterError, match="rpp.*start to the goal only.*1 waypoint"):
        make_agent("rpp", s)
    from terrainnav.planning.rpp import RPPAgent

    with pytest.raises(InvalidParameterError, match="waypoint"):
        run_mission(s, [], RPPAgent(s.probabilities), np.random.default_rng(0))


def test_utility_modes():
    with pytest.raises(InvalidParameterError, match="utility must be one of"):
        make_agent("lambda=1:utility=all")
    assert make_agent("lambda=1:utility=tour").utility_mode == "tour"
    # without waypoints the two modes are one tree, the same mission
    s = random_scenario(3).with_waypoints(())
    a = run_mission(s, [], make_agent("lambda=3:n=3:r=2"), np.random.default_rng(5))
    b = run_mission(s, [], make_agent("lambda=3:n=3:r=2:utility=tour"), np.random.default_rng(5))
    np.testing.assert_array_equal(a.path, b.path)


# -- many missions: simulate, the trials CSV, the tuner ---------------------------------
def small_tour_scenario():
    from terrainnav import envs

    s = envs.plateau_map(p=0.5, n_chokepoints=6)
    rc = {tuple(v): i for i, v in enumerate(s.graph.node_rc.tolist())}
    return s.with_waypoints((rc[(2, 9)], rc[(9, 2)]))


def test_simulate_flies_the_waypoints_and_records_them(tmp_path):
    from terrainnav.records import WAYPOINT_COLUMNS, read_trials_csv, write_trials_csv
    from terrainnav.simulate import simulate

    s = small_tour_scenario()
    kw = dict(trials=6, seed=2, keep_missions=True)
    rows = simulate(s, ["sp", "lambda=0", "lambda=3"], **kw)
    par = simulate(s, ["sp", "lambda=0", "lambda=3"], jobs=2, **kw)
    assert [r.row() | {"plan_ms": 0} for r in rows] == [r.row() | {"plan_ms": 0} for r in par]
    for r in rows:
        m = r.mission
        assert r.waypoints == s.waypoints == m.waypoints and r.waypoint_steps == m.waypoint_steps
        assert r.reached == r.connected and (r.waypoints_reached == 2 or not r.connected)
        assert m.cost >= m.true_cost - 1e-9 if r.connected else r.status != "reached"
    for sp, zero in zip(rows[0::3], rows[1::3]):                    # lambda = 0 is SP, trial by trial
        assert (sp.cost, sp.steps, sp.replans, sp.waypoint_steps) == \
            (zero.cost, zero.steps, zero.replans, zero.waypoint_steps)
    p = write_trials_csv(rows, tmp_path / "t.csv")
    header = p.read_text().splitlines()[0].split(",")
    assert tuple(header[-3:]) == WAYPOINT_COLUMNS
    back = read_trials_csv(p)
    assert [(b.waypoints, b.waypoint_steps) for b in back] == [(r.waypoints, r.waypoint_steps) for r in rows]
    plain = simulate(s.with_waypoints(()), ["sp"], trials=2, seed=2)      # no waypoints: no tour columns
    p = write_trials_csv(plain, tmp_path / "p.csv")
    assert not set(WAYPOINT_COLUMNS) & set(p.read_text().splitlines()[0].split(","))
    with pytest.raises(InvalidParameterError, match="waypoint"):
        simulate(s, ["rpp"], trials=1)


def test_the_tuner_flies_tours():
    from terrainnav.simulate import simulate
    from terrainnav.tuning import scaled_probabilities, tune_lambda
    from terrainnav.tuning.flights import connected_realizations

    s = small_tour_scenario()
    assert scaled_probabilities(s, 0.5).waypoints == s.waypoints
    _, reals, _ = connected_realizations(s, 5, seed=1)
    for r in reals:                                                  # every leg connected
        legs = oracle_legs(true_digraph(s.graph, s.blocked_mask(r)), s.stops)
        assert all(np.isfinite(legs))
    res = tune_lambda(s, lambdas=(3,), trials=4, seed=1, halving=False, robustness=False)
    sp = simulate(s, ["sp"], realizations=[list(x) for x in res.realizations], seed=1)
    assert [r.cost for r in sp] == res.costs[0.0]                   # the tuner's SP flies the same tours


def test_the_gain_predictor_sums_the_legs():
    import dataclasses

    from terrainnav.tuning import predict_gain

    s = small_tour_scenario()
    tour = predict_gain(s, seed=3)
    legs = [predict_gain(dataclasses.replace(s, start=a, goal=b, waypoints=()), seed=3)
            for a, b in zip(s.stops[:-1], s.stops[1:])]
    assert tour.gain == pytest.approx(sum(x.gain for x in legs))
    assert tour.sp_cost == pytest.approx(sum(x.sp_cost for x in legs))
    assert tour.sp_cost == pytest.approx(shortest_tour(s.graph, s.stops)[1])
    assert tour.risks == sum(x.risks for x in legs)


@pytest.mark.parametrize("bad, match", [
    (5, "waypoints must be a sequence"), ("12", "waypoints must be a sequence"), ({1: 2}, "must be a sequence"),
    ([1.0], r"waypoints\[0\] = 1.0 is not a node id"), ([True], r"waypoints\[0\] = True"), ([[1]], r"\[0\] = \[1\]"),
    ([-1], r"waypoints\[0\] = -1"), ([2 ** 64], r"waypoints\[0\] = 18446744073709551616"),
    ([1, 1], r"waypoints\[1\] = 1 equals its neighbour waypoints\[0\]"), ([0], "waypoints\\[0\\] = 0 equals its neighbour start"),
    ([1, 3], "goal = 3 equals its neighbour waypoints\\[1\\]"), ([1, 2] * 501, "1002 waypoints; a scenario takes at most 1000"),
])
def test_bad_waypoints_are_refused(bad, match):
    from terrainnav.errors import InvalidScenarioError

    g = Graph.from_edges(4, [[0, 1], [1, 2], [2, 3]], [1.0, 1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 3)
    with pytest.raises(InvalidScenarioError, match=match):
        s.with_waypoints(bad) if isinstance(bad, list) else Scenario(g, s.visibility, 0, 3, waypoints=bad)
    assert Scenario(g, s.visibility, 0, 3, waypoints=None).waypoints == ()
    assert s.with_waypoints(np.array([1, 2, 1])).waypoints == (1, 2, 1)


def test_a_waypoint_on_a_nodata_cell_is_refused():
    from terrainnav.errors import InvalidScenarioError

    t = Terrain.from_array(np.arange(6.0).reshape(2, 3))
    g = grid_graph(t, 4)
    hole = Terrain.from_array(np.where(np.arange(6).reshape(2, 3) == 4, np.nan, np.arange(6.0).reshape(2, 3)))
    with pytest.raises(InvalidScenarioError, match=r"waypoints\[0\] = node 4 lies on an invalid \(nodata\) cell"):
        Scenario(g, Visibility.incident_only(g), 0, 5, terrain=hole, waypoints=(4,))


@pytest.mark.parametrize("spec", ["hop:k=8", "oro:k=4", "optimal"])
def test_the_prior_agents_fly_tours_too(spec):
    """The agents given the prior plan to ``Knowledge.target``: the tour invariants hold for them."""
    flown = 0
    for seed in range(12):
        s = random_scenario(seed)
        if not s.n_obstacles:
            continue
        real = tuple(range(0, s.n_obstacles, 2))
        blocked = s.blocked_mask(real)
        m = run_mission(s, real, make_agent(spec, s), np.random.default_rng(seed))
        check_tour(s, m, blocked, oracle_legs(true_digraph(s.graph, blocked), s.stops))
        flown += 1
    assert flown >= 5


@pytest.mark.parametrize("seed", range(12))
def test_a_tour_prices_each_legs_view_with_its_own_utility(seed, monkeypatch):
    """The preview's gains on a tour, against a plain walk over the legs (an edge seen once adds no more)."""
    from terrainnav import route

    s = random_scenario(seed)
    if not all(np.isfinite(oracle_legs(true_digraph(s.graph, np.zeros(s.graph.n_edges, bool)), s.stops))):
        return
    t = plan_tour(s, RewardAgent(3.0, n=3, r=2), np.random.default_rng(0))
    assert len(t.utilities) == len(t.legs)
    monkeypatch.setattr(route, "TOP_VANTAGE", 10**6)
    got = route._tour_gains(s, t)
    g, want, seen, step0 = s.graph, [], set(), 0
    for i, (leg, u) in enumerate(zip(t.legs, t.utilities)):
        path = leg.path.tolist()
        for j, v in enumerate(path[:-1]):
            new = {int(e) for e in s.visibility.row(v) if u[e] > 0} - seen
            seen |= new
            gain = sum(u[e] for e in new if v not in g.edges[e].tolist())
            if gain > 0:
                want.append((i, step0 + j, v, round(gain, 6)))
        step0 += len(path) - 1
    assert sorted((d["leg"], d["step"], d["node"], d["gain"]) for d in got) == sorted(want)
    assert [d["gain"] for d in got] == sorted((d["gain"] for d in got), reverse=True)
    joined = t.path.tolist()
    assert all(joined[d["step"]] == d["node"] for d in got)
