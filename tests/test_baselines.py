"""``terrainnav experiment baselines --quick``: its outputs, and the statistics of its table."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from terrainnav.cli.main import cli
from terrainnav.experiments.baseline_stats import relative
from terrainnav.experiments.baselines import AGENTS, OPTIMAL_MAPS, map_plan, optimal_available
from terrainnav.experiments.output import read_csv


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("baselines") / "run"
    r = CliRunner().invoke(cli, ["experiment", "baselines", "--quick", "--out", str(out), "--seed", "2",
                                 "--no-progress"])
    assert r.exit_code == 0, r.output
    assert "Baselines" in r.output
    return out


def test_quick_run_writes_every_output(quick):
    for name in ("table.md", "table.csv", "trials.csv", "run.json", "baselines.png"):
        assert (quick / name).is_file(), name
    info = json.loads((quick / "run.json").read_text())
    assert info["experiment"] == "baselines" and info["quick"] is True
    assert [m["group"] for m in info["maps"]] == [m["name"] for m in map_plan(True)]
    table = read_csv(quick / "table.csv")
    groups = list(dict.fromkeys(r["map"] for r in table))
    assert groups == list(dict.fromkeys(m["name"] for m in map_plan(True)))
    for grp in groups:
        agents = [r["agent"] for r in table if r["map"] == grp]
        want = [a for a in AGENTS if a != "optimal" or grp in OPTIMAL_MAPS]
        assert agents == want, grp
    for r in table:
        if r["agent"] == "optimal" and not optimal_available():
            assert r["note"].startswith("not run")
            continue
        assert float(r["ci_lo"]) <= float(r["mean"]) <= float(r["ci_hi"])
        assert float(r["plan_ms"]) > 0
        if r["agent"] == "sp":
            assert float(r["gain_index_pct"]) == 0.0
        if r["agent"] == "sp:ties=random":
            assert float(r["gain_random_pct"]) == 0.0


def test_quick_trials_are_honest_missions(quick):
    trials = read_csv(quick / "trials.csv")
    assert {"map", "group", "p"} <= set(trials[0])
    keys = {}
    for t in trials:
        if t["connected"] == "1":
            assert t["reached"] == "1"
            assert float(t["cost"]) >= float(t["true_cost"]) - 1e-9
        keys.setdefault((t["map"], t["trial"]), set()).add(t["blocked"])
    assert all(len(v) == 1 for v in keys.values())          # every agent flew the same realisation


def test_relative_gap_is_paired_over_shared_realisations():
    a = {("m", 0): (12.0, 1.0), ("m", 1): (11.0, 1.0), ("m", 2): (30.0, 1.0), ("m", 3): (9.0, 1.0)}
    opt = {("m", 0): (10.0, 1.0), ("m", 1): (10.0, 1.0), ("m", 2): (10.0, 1.0)}   # trial 3 not counted
    gap, lo, hi = relative(a, opt)
    d = np.array([2.0, 1.0, 20.0])
    assert gap == pytest.approx(100 * d.mean() / 10.0)
    half = 4.302652729911275 * d.std(ddof=1) / np.sqrt(3)                      # t(0.975, 2)
    assert (lo, hi) == pytest.approx((100 * (d.mean() - half) / 10, 100 * (d.mean() + half) / 10))
    gain, glo, ghi = relative(opt, a, sign=-1.0)     # how much cheaper opt is than a, relative to a
    assert gain == pytest.approx(100 * d.mean() / np.mean([12.0, 11.0, 30.0]))
    assert glo <= gain <= ghi


def test_report_rewrites_the_blocks_of_reproduction_md_from_quick_runs(quick, tmp_path):
    from pathlib import Path

    from terrainnav.experiments.report import BLOCKS, render

    plateau = tmp_path / "plateau-quick"
    r = CliRunner().invoke(cli, ["experiment", "plateau", "--quick", "--out", str(plateau), "--no-progress"])
    assert r.exit_code == 0, r.output
    runs = tmp_path / "runs"
    runs.mkdir()
    for name in ("plateau", "plateau-code"):
        (runs / name).symlink_to(plateau)
    (runs / "baselines").symlink_to(quick)
    doc = Path(__file__).resolve().parent.parent / "docs" / "reproduction.md"
    copy = tmp_path / "reproduction.md"
    copy.write_text(doc.read_text(encoding="utf-8"), encoding="utf-8")
    status = render(copy, runs)
    assert set(status) == set(BLOCKS)                      # every block the generator knows is in the document
    assert status["table1"] == status["baselines"] == "written"
    assert status["table2"] == status["wall-times"] == "missing procedural"
    assert status["table4-code"] == "missing ablation-code"
    before, after = doc.read_text(encoding="utf-8"), copy.read_text(encoding="utf-8")
    strip = lambda t: re.sub(r"<!-- generated: ([\w-]+) .*?<!-- end generated: \1 -->", "", t, flags=re.S)  # noqa: E731
    assert strip(before) == strip(after)                   # nothing outside the blocks changed
    table = read_csv(plateau / "table.csv")
    sp = next(row for row in table if row["agent"] == "sp")
    assert f"| SP | 43.75 | 16.05 | 2.5 | {float(sp['mean']):.2f} |" in after
    assert "quick run, seed 0" in after
    assert render(copy, runs) == status and copy.read_text(encoding="utf-8") == after   # idempotent
