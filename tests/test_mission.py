"""Mission invariants on many small random scenarios (Hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav.errors import InvalidParameterError, InvalidScenarioError
from terrainnav.graph import Graph, grid_graph
from terrainnav.mission import MissionStatus, run_mission
from terrainnav.planning.agents import RewardAgent, ShortestPathAgent
from terrainnav.planning.base import Agent, Plan
from terrainnav.planning.sampling import shortest_path
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.terrain import Terrain
from terrainnav.visibility import Visibility


def random_scenario(seed, h, w, n_obst):
    rng = np.random.default_rng(seed)
    g = grid_graph(Terrain.from_array(rng.random((h, w)) * 30, height_range=(0, 10)), 4)
    lists = [rng.choice(g.n_edges, size=int(rng.integers(0, 6)), replace=False) for _ in range(g.n_nodes)]
    obst = tuple(Obstacle(rng.choice(g.n_edges, size=int(rng.integers(1, 4)), replace=False), 0.5)
                 for _ in range(n_obst))
    return Scenario(g, Visibility.from_lists(g, lists), 0, g.n_nodes - 1, obst)


def check_walk(s, m, blocked_mask):
    g = s.graph
    assert m.path[0] == s.start
    if len(m.path) > 1:
        assert not blocked_mask[g.path_edges(m.path)].any()  # never over a blocked edge
        assert m.cost == pytest.approx(g.path_cost(m.path), rel=1e-12)
    assert m.steps == len(m.path) - 1
    assert m.reached == m.connected  # reaches the goal whenever the true graph connects it
    if m.reached:
        assert m.path[-1] == s.goal and m.status == "reached"
        assert m.cost >= m.true_cost - 1e-9
    else:
        assert m.status == "cut-off"
    for step, p in m.intended:
        assert p[0] == m.path[step]


scenarios = st.builds(random_scenario, st.integers(0, 2 ** 31), st.integers(2, 5), st.integers(3, 6),
                      st.integers(0, 4))


@settings(max_examples=30, deadline=None)
@given(s=scenarios, data=st.data())
def test_invariants_and_lambda_zero_is_sp(s, data):
    real = tuple(i for i in range(s.n_obstacles) if data.draw(st.booleans()))
    blocked = s.blocked_mask(real)
    seed = data.draw(st.integers(0, 2 ** 31))
    sp = run_mission(s, real, ShortestPathAgent(), np.random.default_rng(seed))
    zero = run_mission(s, real, RewardAgent(0.0, n=3, r=2), np.random.default_rng(seed + 1))
    look = run_mission(s, real, RewardAgent(3.0, n=3, r=2), np.random.default_rng(seed))
    for m in (sp, zero, look):
        check_walk(s, m, blocked)
    np.testing.assert_array_equal(zero.path, sp.path)
    assert (zero.cost, zero.replans, len(zero.intended)) == (sp.cost, sp.replans, len(sp.intended))
    for (a, p), (b, q) in zip(zero.intended, sp.intended):
        assert a == b
        np.testing.assert_array_equal(p, q)
    again = run_mission(s, real, RewardAgent(3.0, n=3, r=2), np.random.default_rng(seed))
    np.testing.assert_array_equal(again.path, look.path)
    assert again.cost == look.cost and again.vantage_points == look.vantage_points
    if not real:
        assert sp.cost == pytest.approx(shortest_path(s.graph, s.start, s.goal)[1], rel=1e-12)
        assert sp.cost == pytest.approx(sp.true_cost, rel=1e-12)


def test_disconnected_realisation_ends_cleanly():
    g = Graph.from_edges(4, [[0, 1], [1, 2], [2, 3], [0, 2]], [1.0, 1.0, 1.0, 3.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([3], 0.5),))  # edge 3 is 2-3, a bridge
    for agent in (ShortestPathAgent(), RewardAgent(2.0)):
        m = run_mission(s, [0], agent, np.random.default_rng(0))
        assert not m.reached and not m.connected and m.status == "cut-off"
        assert m.path.tolist() == [0, 1, 2] and m.observed_blocked.tolist() == [3]
        assert m.true_cost == float("inf")


class Cheater(Agent):
    """Plans straight over whatever is there, never replans."""

    name = "cheater"

    def plan(self, k):
        p, c = shortest_path(k.scenario.graph, k.node, k.scenario.goal)
        return Plan(p, c)

    def needs_replan(self, *a):
        return False


class Looper(Agent):
    name = "looper"

    def plan(self, k):
        nb = int(k.scenario.graph.neighbors(k.node)[0])
        return Plan(np.array([k.node, nb]), 1.0)


def test_blocked_crossing_raises_and_step_limit_guards():
    g = Graph.from_edges(3, [[0, 1], [1, 2], [0, 2]], [1.0, 1.0, 5.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, (Obstacle([2], 0.5),))  # 1-2
    with pytest.raises(RuntimeError, match="tried to cross blocked edge 2"):
        run_mission(s, [0], Cheater(), np.random.default_rng(0))
    m = run_mission(s, [], Looper(), np.random.default_rng(0), max_steps=7)
    assert m.status == "step-limit" and not m.reached and m.steps == 7


def test_statuses_are_an_enum_written_as_their_strings():
    import csv
    import io
    import json

    g = Graph.from_edges(3, [[0, 1], [1, 2], [0, 2]], [1.0, 1.0, 5.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, (Obstacle([1, 2], 0.5),))  # 1-2 and 0-2
    ends = {run_mission(s, b, ShortestPathAgent(), np.random.default_rng(0)).status for b in ([], [0])}
    ends.add(run_mission(s, [], Looper(), np.random.default_rng(0), max_steps=3).status)
    via = Scenario(g, Visibility.incident_only(g), 0, 1, (Obstacle([1, 2], 0.5),), waypoints=(2,))
    ends.add(run_mission(via, [0], ShortestPathAgent(), np.random.default_rng(0)).status)  # node 2 cut off
    assert ends == set(MissionStatus) and all(isinstance(e, MissionStatus) for e in ends)
    out = io.StringIO()
    csv.writer(out).writerow(sorted(ends))
    names = ["cut-off", "reached", "step-limit", "waypoint-cut-off"]
    assert out.getvalue().strip() == ",".join(names)
    assert json.loads(json.dumps(sorted(ends))) == names
    assert [f"{e}" for e in sorted(ends)] == names


def test_bad_blocked_argument():
    g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 2, (Obstacle([1], 0.5),))
    with pytest.raises(InvalidScenarioError, match="realisation names obstacle 3"):
        run_mission(s, [3], ShortestPathAgent(), np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="blocked mask must have shape"):
        run_mission(s, np.zeros(5, bool), ShortestPathAgent(), np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        run_mission(s, [], ShortestPathAgent(), 0)
    m = run_mission(s, np.array([False, True]), ShortestPathAgent(), np.random.default_rng(0))
    assert not m.reached and m.blocked == ()
