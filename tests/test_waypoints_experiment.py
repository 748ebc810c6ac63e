"""``terrainnav experiment waypoints --quick``: tours and their separate legs on the same realisations,
the best order no worse in expectation than the given one, tours drawn reproducibly."""

from __future__ import annotations

import json
from collections import defaultdict

import numpy as np
import pytest
from click.testing import CliRunner

from terrainnav.cli.main import cli
from terrainnav.experiments.output import read_csv
from terrainnav.experiments.waypoints import AGENTS, draw_tours


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("wp") / "waypoints"
    r = CliRunner().invoke(cli, ["experiment", "waypoints", "--quick", "--out", str(out), "--seed", "3",
                                 "--no-progress"])
    assert r.exit_code == 0, r.output
    assert "Waypoints" in r.output
    return out


def test_outputs_and_columns(quick):
    for name in ("table.md", "table.csv", "trials.csv", "run.json", "gains.png"):
        assert (quick / name).is_file(), name
    rows = read_csv(quick / "trials.csv")
    head = list(rows[0])
    assert head[:7] == ["trial", "agent", "cost", "steps", "replans", "plan_ms", "reached"]
    for col in ("map", "tour", "n_waypoints", "order", "mode", "leg", "waypoints", "waypoint_steps"):
        assert col in head
    table = read_csv(quick / "table.csv")
    assert {r["map"] for r in table} == {"plateau", "terrain"}
    assert {r["n_waypoints"] for r in table} == {"2", "3", "4", "all"}
    assert {r["order"] for r in table} == {"given", "best"}
    for r in table:  # the difference of the gains, with a bootstrap interval
        for k in ("lambda1", "lambda3"):
            d, lo, hi = (float(r[f"tour_minus_legs_{k}{s}"]) for s in ("", "_lo", "_hi"))
            assert lo <= hi
            assert float(r[f"gain_{k}_tour"]) - float(r[f"gain_{k}_legs"]) == pytest.approx(d)


def test_every_tour_is_flown_whole_and_leg_by_leg(quick):
    info = json.loads((quick / "run.json").read_text())
    tours = {(t["map"], t["tour"], t["order"]): t for t in info["tours"]}
    flights = defaultdict(list)
    for r in read_csv(quick / "trials.csv"):
        flights[(r["map"], int(r["tour"]), r["order"], r["agent"], int(r["trial"]))].append(r)
    assert {k[3] for k in flights} == set(AGENTS)
    for (name, t, order, agent, trial), rs in flights.items():
        tour = [r for r in rs if r["mode"] == "tour"]
        legs = sorted((r for r in rs if r["mode"] == "legs"), key=lambda r: int(r["leg"]))
        wps = tours[(name, t, order)]["waypoints"]
        assert len(tour) == 1 and len(legs) == len(wps) + 1
        assert [int(w) for w in tour[0]["waypoints"].split(";")] == wps
        assert all(r["waypoints"] == "" for r in legs)
        assert len({r["blocked"] for r in rs}) == 1  # one realisation for the tour and its legs
        # oracle: the shortest tour through the stops is the sum of its legs' shortest paths
        assert float(tour[0]["true_cost"]) == pytest.approx(sum(float(r["true_cost"]) for r in legs))
        for r in rs:
            if r["connected"] == "1":
                assert r["reached"] == "1" and float(r["cost"]) >= float(r["true_cost"]) - 1e-9
        if tour[0]["reached"] == "1":
            assert len(tour[0]["waypoint_steps"].split(";")) == len(wps)


def test_best_order_expects_no_more_than_the_given_one(quick):
    info = json.loads((quick / "run.json").read_text())
    by = {(t["map"], t["tour"], t["order"]): t for t in info["tours"]}
    for (name, t, order), tour in by.items():
        if order == "best":
            given = by[(name, t, "given")]
            assert sorted(tour["waypoints"]) == sorted(given["waypoints"])
            assert tour["expected_cost"] <= given["expected_cost"] + 1e-9


def test_tours_are_drawn_reproducibly_and_apart():
    from terrainnav.envs import plateau_map

    s = plateau_map(n_chokepoints=6)
    a = draw_tours(s, (2, 3, 4), 2, np.random.default_rng(7))
    assert a == draw_tours(s, (2, 3, 4), 2, np.random.default_rng(7))
    assert [len(t) for t in a] == [2, 2, 3, 3, 4, 4]
    rc = s.graph.node_rc
    banned = {int(v) for o in s.obstacles for v in s.graph.edges[o.edges].ravel()}
    for t in a:
        stops = [s.start, *t, s.goal]
        for i, u in enumerate(stops):
            for v in stops[i + 1:]:
                assert np.abs(rc[u] - rc[v]).max() >= 2
        assert not banned & set(t)
