"""HOP and ORO: mission invariants on random scenarios, the posterior their worlds come from, seeding."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav.errors import InvalidParameterError, InvalidScenarioError
from terrainnav.graph import Graph
from terrainnav.mission import run_mission
from terrainnav.planning.agents import make_agent
from terrainnav.planning.base import Knowledge
from terrainnav.planning.hindsight import HOPAgent, WorldSampler
from terrainnav.planning.rollout import OROAgent
from terrainnav.planning.sampling import shortest_path
from terrainnav.scenario import Obstacle, Scenario
from terrainnav.simulate import simulate
from terrainnav.visibility import Visibility

from test_mission import check_walk, random_scenario  # the mission tests' random maps and walk invariants


def overlapping_scenario(seed, h, w, n_obst):
    """Like ``random_scenario``, with obstacles that may share edges and probabilities of 0 and 1."""
    s = random_scenario(seed, h, w, 0)
    rng = np.random.default_rng(seed + 1)
    pool = rng.choice(s.graph.n_edges, size=min(s.graph.n_edges, 2 * n_obst + 1), replace=False)
    obst = tuple(Obstacle(rng.choice(pool, size=int(rng.integers(1, 4)), replace=False),
                          float(rng.choice([0.0, 0.3, 0.5, 0.8, 1.0]))) for _ in range(n_obst))
    return Scenario(s.graph, s.visibility, s.start, s.goal, obst)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 31), h=st.integers(2, 5), w=st.integers(3, 6), k=st.integers(0, 5),
       shared=st.booleans(), data=st.data())
def test_hop_and_oro_missions_keep_the_invariants(seed, h, w, k, shared, data):
    s = (overlapping_scenario if shared else random_scenario)(seed, h, w, k)
    real = tuple(i for i in range(s.n_obstacles) if data.draw(st.booleans()))
    blocked = s.blocked_mask(real)
    for spec in ("hop:k=8", "oro:k=8"):
        m = run_mission(s, real, make_agent(spec, s), np.random.default_rng(seed))
        check_walk(s, m, blocked)       # reaches the goal iff connected, never below the true shortest path
        again = run_mission(s, real, make_agent(spec, s), np.random.default_rng(seed))
        np.testing.assert_array_equal(again.path, m.path)


def test_hop_and_oro_reach_the_goal_on_every_world_of_a_grid():
    s = random_scenario(7, 5, 6, 4)
    for real in itertools.chain.from_iterable(itertools.combinations(range(4), r) for r in range(5)):
        for spec in ("hop:k=4", "oro:k=4"):
            m = run_mission(s, real, make_agent(spec, s), np.random.default_rng(len(real)))
            check_walk(s, m, s.blocked_mask(real))


def brute_posterior(s, know):
    """Exact posterior over blocked-obstacle sets given ``know``, conditioned on reaching the target."""
    g = s.graph
    seen_open = know.observed & know.open_mask
    out = {}
    for bits in itertools.product([0, 1], repeat=s.n_obstacles):
        mask = s.blocked_mask([i for i, b in enumerate(bits) if b])
        if (mask & seen_open).any() or not mask[~know.open_mask].all():
            continue
        world = know.open_mask & ~mask
        if shortest_path(g, know.node, know.target, open_mask=world)[0] is None:
            continue
        pr = np.prod([o.p if b else 1 - o.p for o, b in zip(s.obstacles, bits)])
        if pr > 0:
            key = world.tobytes()
            out[key] = out.get(key, 0.0) + pr
    z = sum(out.values())
    return {k: v / z for k, v in out.items()}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_worlds_follow_the_posterior_conditioned_on_connectivity(seed):
    s = overlapping_scenario(seed, 3, 4, 4)
    g = s.graph
    rng = np.random.default_rng(seed)
    truth = s.blocked_mask(s.draw_realization(rng))
    know = Knowledge(s, s.start, np.ones(g.n_edges, bool), np.zeros(g.n_edges, bool))
    seen = rng.choice(g.n_edges, 5, replace=False)
    know.observed[seen] = True
    know.open_mask[seen[truth[seen]]] = False
    exact = brute_posterior(s, know)
    if not exact:
        pytest.skip("this knowledge leaves no connected world")
    masks, fields, _ = WorldSampler(s, s.probabilities).draw(know, np.random.default_rng(0), 4000, 10 ** 6)
    assert len(masks) == 4000
    counts = {}
    for m, d in zip(masks, fields):
        assert np.isfinite(d[know.node])
        counts[m.tobytes()] = counts.get(m.tobytes(), 0) + 1
    assert set(counts) <= set(exact)
    for key, p in exact.items():
        n = counts.get(key, 0)
        assert abs(n - 4000 * p) <= 5 * np.sqrt(4000 * p * (1 - p)) + 2


def test_no_connected_world_falls_back_to_the_known_graph():
    # 0-1-3 and 0-2-3; the obstacle blocks both routes' last edges, with probability 1
    g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 1.0, 1.0])
    s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2, 3], 1.0),))   # edges 1-3 and 2-3
    for cls in (HOPAgent, OROAgent):
        a = cls(s.probabilities, k=4, tries=4)
        m = run_mission(s, [0], a, np.random.default_rng(0))
        assert m.status == "cut-off" and not m.reached and a.stats["fallbacks"] >= 1
        m = run_mission(s, [], cls(s.probabilities, k=4, tries=4), np.random.default_rng(0))
        assert m.reached and m.cost == 2.0


def test_they_plan_to_the_knowledge_target():
    s = random_scenario(3, 4, 5, 2)
    g = s.graph
    for spec in ("hop", "oro"):
        a = make_agent(spec, s)
        a.begin(s, np.random.default_rng(0))
        know = Knowledge(s, s.start, np.ones(g.n_edges, bool), np.zeros(g.n_edges, bool), goal=7)
        plan = a.plan(know)
        assert plan.path[0] == s.start
        if spec == "hop":
            assert plan.path[-1] == 7


def test_jobs_do_not_change_hop_and_oro():
    s = random_scenario(11, 4, 6, 4)
    one = simulate(s, ["hop:k=8", "oro:k=8"], trials=6, seed=3, jobs=1)
    two = simulate(s, ["hop:k=8", "oro:k=8"], trials=6, seed=3, jobs=2)
    assert [(r.trial, r.agent, r.cost, r.steps) for r in one] == [(r.trial, r.agent, r.cost, r.steps) for r in two]


def test_specs_and_bad_options():
    s = random_scenario(3, 4, 5, 2)
    assert make_agent("hop:k=16", s).k == 16 and make_agent("oro", s).k == 32
    assert make_agent("oro:k=4:tries=9", s).tries == 9
    for bad in ("hop:k=0", "hop:k=2.5", "oro:tries=3", "hop:bogus=1", "oro:k=100000"):
        with pytest.raises(InvalidParameterError):
            make_agent(bad, s)
    with pytest.raises(InvalidParameterError, match="scenario"):
        make_agent("hop")
    other = random_scenario(3, 4, 5, 3)
    with pytest.raises(InvalidScenarioError):
        run_mission(other, [], make_agent("hop", s), np.random.default_rng(0))
