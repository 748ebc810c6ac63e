"""Every ``--quick`` experiment completes with the right table; same seed => same table;
``--jobs`` and ``--dask`` give the same numbers as a local run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from terrainnav.cli.main import cli
from terrainnav.experiments import get
from terrainnav.experiments.output import fmt_mean_std, read_csv, run_counts
from terrainnav.experiments.units import agent_specs
from terrainnav.records import COLUMNS, Trial, summarize

CORE_COLUMNS = ["trial", "agent", "cost", "steps", "replans", "plan_ms", "reached"]


def run_cli(*args):
    return CliRunner().invoke(cli, ["experiment", *args, "--no-progress"])


def check_outputs(out, extra_columns, pngs):
    for name in ("table.md", "table.csv", "trials.csv", "run.json", *pngs):
        assert (out / name).is_file(), name
    trials = read_csv(out / "trials.csv")
    header = list(trials[0])
    assert header[:7] == CORE_COLUMNS
    for col in extra_columns:
        assert col in header
    info = json.loads((out / "run.json").read_text())
    for key in ("command", "seed", "versions", "wall_time_s", "options"):
        assert key in info
    assert info["versions"]["numpy"] == np.__version__
    return trials, read_csv(out / "table.csv")


@pytest.fixture(scope="module")
def quick_runs(tmp_path_factory):
    """Each quick experiment once, through the CLI."""
    base = tmp_path_factory.mktemp("exp")
    out = {}
    for name in ("plateau", "ablation", "procedural", "terrain"):
        r = run_cli(name, "--quick", "--out", str(base / name), "--seed", "3")
        assert r.exit_code == 0, r.output
        assert "Table" in r.output
        out[name] = base / name
    return out


@pytest.mark.slow
def test_plateau_quick(quick_runs):
    trials, table = check_outputs(quick_runs["plateau"], ["p", "map", "connected"], ["plateau_map.png"])
    assert [row["agent"] for row in table] == ["sp", "sp:ties=random", "rpp", "lambda=3"]
    assert {"mean", "std", "runtime_ms", "n_runs", "paper_mean"} <= set(table[0])
    assert len(trials) == 6 * 4                       # 6 realisations x 4 agents
    mean = {a: np.mean([float(t["cost"]) for t in trials if t["agent"] == a]) for a in ("sp", "sp:ties=random",
                                                                                       "lambda=3")}
    assert np.isclose(float(table[0]["mean"]), mean["sp"])
    assert min(float(t["cost"]) for t in trials if t["agent"].startswith("sp")) >= 22.0
    lam = table[3]                                    # lambda = 3's gain over SP under each tie rule
    for key, base in (("gain_sp", "sp"), ("gain_sp_random", "sp:ties=random")):
        assert np.isclose(float(lam[key]), 100 * (mean[base] - mean["lambda=3"]) / mean[base])


@pytest.mark.slow
def test_ablation_quick(quick_runs):
    trials, table = check_outputs(quick_runs["ablation"], ["p"], [])
    assert [float(r["p"]) for r in table] == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    for agent in ("sp", "lambda0", "lambda3", "lambda10", "sp_random"):
        assert f"{agent}_mean" in table[0] and f"{agent}_std" in table[0]
    assert float(table[0]["sp_mean"]) == 22.0 and float(table[0]["sp_std"]) == 0.0   # p = 0
    for row in table:                                 # every lambda's gain over both SPs, from the means
        for lam in ("lambda0", "lambda3", "lambda10"):
            for base in ("sp", "sp_random"):
                want = 100 * (float(row[f"{base}_mean"]) - float(row[f"{lam}_mean"])) / float(row[f"{base}_mean"])
                assert np.isclose(float(row[f"{lam}_gain_{base}"]), want)
        assert float(row["lambda0_gain_sp"]) == 0.0
    # lambda = 0 is the SP agent, trial by trial
    by = {(t["p"], t["trial"], t["agent"]): t["cost"] for t in trials}
    assert all(by[(p, tr, "lambda=0")] == c for (p, tr, a), c in by.items() if a == "sp")


@pytest.mark.slow
def test_procedural_quick(quick_runs):
    trials, table = check_outputs(quick_runs["procedural"], ["p", "category", "size", "map"],
                                  ["improvement.png", "maps.png"])
    cats = [(r["category"], r["agent"]) for r in table]
    assert cats == [(c, a) for c in ("dense", "lowblock", "six", "standard", "overall")
                    for a in ("lambda=0", "lambda=3", "sp:ties=random")]
    for lam, l0, spr in zip(table[1::3], table[0::3], table[2::3]):
        assert np.isclose(float(lam["gain_sp"]), 100 * (float(l0["mean"]) - float(lam["mean"])) / float(l0["mean"]))
        assert np.isclose(float(lam["gain_sp_random"]),
                          100 * (float(spr["mean"]) - float(lam["mean"])) / float(spr["mean"]))
    assert (quick_runs["procedural"] / "maps.csv").is_file()
    assert {t["category"] for t in trials} == {"dense", "lowblock", "six", "standard"}
    assert {float(t["p"]) for t in trials if t["category"] == "lowblock"} == {0.4}


@pytest.mark.slow
def test_terrain_quick(quick_runs):
    trials, table = check_outputs(quick_runs["terrain"], ["p"], ["routes.png"])
    assert [float(r["p"]) for r in table] == [0.0, 0.2, 0.4, 0.6, 0.8]
    for agent in ("sp", "lambda1", "lambda3", "sp_random"):
        assert f"{agent}_mean" in table[0]
    assert {"lambda1_gain_sp", "lambda1_gain_sp_random", "lambda3_gain_sp", "lambda3_gain_sp_random"} <= set(table[0])
    assert float(table[0]["sp_std"]) == 0.0           # p = 0: nothing blocked, SP is deterministic
    info = json.loads((quick_runs["terrain"] / "run.json").read_text())
    assert [o["role"] for o in info["obstacles"]] == ["on-path", "valley", "plateau"]


@pytest.mark.slow
def test_same_seed_same_table_and_jobs_do_not_matter(tmp_path, quick_runs):
    r = run_cli("ablation", "--quick", "--out", str(tmp_path / "a"), "--seed", "3", "--jobs", "2")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "a" / "table.csv").read_text() == (quick_runs["ablation"] / "table.csv").read_text()
    r = run_cli("ablation", "--quick", "--out", str(tmp_path / "b"), "--seed", "4")
    assert (tmp_path / "b" / "table.csv").read_text() != (quick_runs["ablation"] / "table.csv").read_text()


@pytest.mark.slow
def test_dask_local_cluster_matches_local_run(tmp_path, quick_runs):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        info = get("ablation").run(tmp_path / "d", quick=True, seed=3, progress=False,
                                   dask=cluster.scheduler_address)
    assert info["options"]["dask"] == cluster.scheduler_address
    assert (tmp_path / "d" / "table.csv").read_text() == (quick_runs["ablation"] / "table.csv").read_text()


def test_code_preset_runs(tmp_path):
    info = get("ablation").run(tmp_path / "c", quick=True, seed=3, progress=False, preset="code", trials=2)
    assert info["options"]["preset"] == "code"
    trials = read_csv(tmp_path / "c" / "trials.csv")
    assert {t["preset"] for t in trials} == {"code"}
    assert {t["agent"] for t in trials} == {"sp", "lambda=0", "lambda=3", "lambda=10", "sp:ties=random"}


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match="unknown experiment"):
        get("nonsense")
    with pytest.raises(ValueError, match="unknown preset"):
        agent_specs(["sp"], "mine")


def test_output_helpers_and_summary_counts():
    assert fmt_mean_std(43.754, 16.046) == "43.75 / 16.05"

    def rec(cost, reached, connected, plan_ms):
        return Trial(0, "a", cost, 1, 0, plan_ms, reached, connected, cost, "", 0, ())

    rows = summarize([rec(2.0, True, True, 1.0), rec(4.0, True, True, 3.0), rec(0.0, False, False, 0.0)])
    assert [{"agent": r["agent"], "mean": r["mean"], "std": r["std"], **run_counts(r), "plan_ms": r["mean_plan_ms"]}
            for r in rows] == [{"agent": "a", "mean": 3.0, "std": 1.0, "n_runs": 2, "n_trials": 3,
                                "n_disconnected": 1, "n_failed": 0, "plan_ms": 2.0}]
    assert set(CORE_COLUMNS) <= set(COLUMNS)
