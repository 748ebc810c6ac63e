"""experiments.units and sweep: a unit is a simulate run with its own seed; blocks are one stream."""

import numpy as np

from terrainnav import envs
from terrainnav.experiments.output import run_counts
from terrainnav.experiments.sweep import agent_key, agent_label, p_sweep
from terrainnav.experiments.units import draw_block, environment_scenario, simulate_unit
from terrainnav.records import summarize
from terrainnav.seeds import derived_seed
from terrainnav.simulate import simulate

SPEC = ("plateau", {"p": 0.5, "n_chokepoints": 6})


def test_environment_scenario_is_built_once_per_recipe():
    a = environment_scenario(*SPEC)
    assert a is environment_scenario("plateau", {"n_chokepoints": 6, "p": 0.5})
    assert a.n_obstacles == envs.plateau_map(p=0.5, n_chokepoints=6).n_obstacles == 6


def test_block_is_drawn_in_turn_from_one_stream():
    s = environment_scenario(*SPEC)
    rng = np.random.default_rng(derived_seed(4, 0, 2))
    assert draw_block(s, 5, 4, 0, 2) == [s.draw_realization(rng) for _ in range(5)]


def test_unit_is_a_simulate_run_with_the_units_seed_and_numbering():
    s = environment_scenario(*SPEC)
    real = draw_block(s, 3, 0, 0)
    unit = {"scenario": SPEC, "agents": ["lambda=3"], "realizations": real, "seed": 77, "trial0": 10,
            "preset": "code", "extra": {"p": 0.5, "map": "plateau"}}
    recs = simulate_unit(unit)
    direct = simulate(s, ["lambda=3:preset=code"], realizations=real, seed=77)
    assert [r.trial for r in recs] == [10, 11, 12] and {r.agent for r in recs} == {"lambda=3"}
    assert [(r.cost, r.steps, r.blocked) for r in recs] == [(r.cost, r.steps, r.blocked) for r in direct]
    assert all(r.extra == {"preset": "code", "p": 0.5, "map": "plateau"} for r in recs)


def test_p_sweep_rows_match_the_records():
    rows, recs = p_sweep("plateau", {"n_chokepoints": 4}, (0.0, 0.5), ("sp", "lambda=0"), {0.0: ((1, 2), (3, 4))},
                         trials=3, seed=1, preset="paper", jobs=1, dask=None, progress=False, chunk=2,
                         desc="t")
    assert [r["p"] for r in rows] == [0.0, 0.5] and len(recs) == 2 * 3 * 2
    assert rows[0]["paper_lambda0_mean"] == 3 and "paper_sp_mean" not in rows[1]
    for row in rows:
        mine = [r.cost for r in recs if r.extra["p"] == row["p"] and r.agent == "sp"]
        assert row["sp_mean"] == np.mean(mine) and row["n_trials"] == 3
        assert row["sp_mean"] == row["lambda0_mean"]                  # lambda = 0 flies as SP
    (s,) = [x for x in summarize(recs, by=("p", "agent")) if x["p"] == 0.5 and x["agent"] == "sp"]
    assert run_counts(s)["n_runs"] == rows[1]["n_runs"]
    assert (agent_key("lambda=10"), agent_label("lambda=3"), agent_label("sp")) == ("lambda10", "λ = 3", "SP")


def test_an_added_agent_leaves_the_other_agents_records_alone():
    kw = dict(trials=4, seed=2, preset="paper", jobs=1, dask=None, progress=False, chunk=2, desc="t")
    few, a = p_sweep("plateau", {"n_chokepoints": 4}, (0.5,), ("sp", "lambda=3"), {}, **kw)
    more, b = p_sweep("plateau", {"n_chokepoints": 4}, (0.5,), ("sp", "lambda=3", "sp:ties=random"), {}, **kw)
    strip = lambda recs: [r.replace(plan_ms=0.0, mission=None) for r in recs]  # noqa: E731
    assert strip(a) == strip([r for r in b if r.agent != "sp:ties=random"])
    assert len(b) == 3 * 4
    row = more[0]
    for base in ("sp", "sp_random"):
        assert row[f"lambda3_gain_{base}"] == 100 * (row[f"{base}_mean"] - row["lambda3_mean"]) / row[f"{base}_mean"]
    assert "lambda3_gain_sp_random" not in few[0] and "paper_sp_random_mean" not in row
    assert (agent_key("sp:ties=random"), agent_label("sp:ties=random")) == ("sp_random", "SP (random ties)")
