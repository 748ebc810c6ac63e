"""terrainnav scenario: start, goal and obstacles (path ovals or GeoJSON polygons) on a map."""

from __future__ import annotations

import hashlib
import json
import os

import numpy as np
import pytest

from terrainnav.scenario import Scenario

from .clitools import assert_error, assert_ok, run


def test_path_ovals_and_geojson_polygons(map_file, tmp_path):
    out = tmp_path / "s.json"
    assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", "--auto-obstacles", 2, "--p", 0.3,
                  "-o", out))
    s = Scenario.load(out)
    assert s.n_obstacles == 2 and s.probabilities.tolist() == [0.3, 0.3]
    assert s.graph.node_rc[s.start].tolist() == [0, 9] and s.graph.node_rc[s.goal].tolist() == [9, 0]
    # GeoJSON in cells: a 2x2 block of cells rows 2-3, cols 5-6 -> its 4 inner edges
    gj = {"type": "FeatureCollection", "coords": "rowcol", "features": [
        {"type": "Feature", "properties": {"p": 0.8},
         "geometry": {"type": "Polygon", "coordinates": [[[2, 5], [4, 5], [4, 7], [2, 7], [2, 5]]]}}]}
    f = tmp_path / "o.geojson"
    f.write_text(json.dumps(gj))
    out2 = tmp_path / "s2.json"
    assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", "--obstacles", f, "-o", out2))
    s2 = Scenario.load(out2)
    ends = s2.graph.node_rc[s2.graph.edges[s2.obstacles[0].edges]]
    assert len(s2.obstacles[0].edges) == 4 and s2.probabilities.tolist() == [0.8]
    assert set(map(tuple, ends.reshape(-1, 2).tolist())) == {(2, 5), (2, 6), (3, 5), (3, 6)}


def test_radii_scale_the_ovals(map_file, tmp_path):
    small, big = tmp_path / "a.json", tmp_path / "b.json"
    for out, radii in ((small, "1,1"), (big, "2,1.5")):
        assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", "--auto-obstacles", 1,
                      "--radii", radii, "-o", out))
    a, b = Scenario.load(small).obstacles[0], Scenario.load(big).obstacles[0]
    assert set(a.edges.tolist()) < set(b.edges.tolist())


@pytest.mark.parametrize("args, match", [
    (["--start", "0,99", "--goal", "9,0", "--auto-obstacles", 1], "off the map"),
    (["--start", "4,4", "--goal", "9,0", "--auto-obstacles", 1], "without data"),
    (["--start", "9,0", "--goal", "9,0", "--auto-obstacles", 1], "same node"),
    (["--start", "0,9", "--goal", "9,0"], "--obstacles FILE.geojson or --auto-obstacles"),
    (["--start", "0,9", "--goal", "9,0", "--auto-obstacles", 1, "--p", 2], "--p"),
    (["--start", "0,9", "--goal", "9,0", "--auto-obstacles", 1, "--radii", "2"], "--radii"),
    (["--start", "0,9", "--goal", "9,0", "--auto-obstacles", 1, "--radii", "2,-1"], "--radii"),
    (["--start", "0,9", "--goal", "9,0", "--obstacles", "nope.geojson"], "cannot read obstacles"),
])
def test_bad_input(map_file, tmp_path, args, match):
    out = tmp_path / "bad.json"
    assert_error(run("scenario", map_file, *args, "-o", out), match)
    assert not out.exists()


@pytest.mark.parametrize("top, match", [
    # the map's metres read in another CRS land nowhere on it; the line names the CRS
    ({"crs": {"type": "name", "properties": {"name": "EPSG:32617"}}}, "(is it on the map, in EPSG:32617?)"),
    ({"crs": {"type": "name", "properties": {"name": "EPSG:32617"}}, "coords": "rowcol"}, "not both"),
    ({"crs": {"type": "link"}}, "'crs' must be"),
])
def test_a_crs_member_the_map_cannot_take_exits_2(map_file, tmp_path, top, match):
    f = tmp_path / "o.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", **top, "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[2, 5], [4, 5], [4, 7], [2, 5]]]}}]}))
    out = tmp_path / "bad.json"
    assert_error(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", "--obstacles", f, "-o", out), match)
    assert not out.exists()


def test_writes_version_2_that_references_the_map(map_file, scenario_file):
    d = json.loads(scenario_file.read_text())
    assert d["version"] == 2 and d["map"]["path"] == "m.npz" and "edges" not in d
    assert d["map"]["sha256"] == hashlib.sha256(map_file.read_bytes()).hexdigest()
    assert scenario_file.stat().st_size < 2000


def test_plan_simulate_and_tune_lambda_read_version_2(scenario_file, tmp_path):
    assert json.loads(scenario_file.read_text())["version"] == 2
    rep = json.loads(assert_ok(run("plan", scenario_file, "--lambda", 1, "--json")).stdout)
    assert rep["start"]["node"] == Scenario.load(scenario_file).start
    assert_ok(run("simulate", scenario_file, "--agents", "sp", "--trials", 2, "--out", tmp_path / "t.csv"))
    assert_ok(run("tune-lambda", scenario_file, "--trials", 2, "--budget", 1, "--out", tmp_path / "tune"))
    assert (tmp_path / "tune" / "tuning.json").exists()


def test_commands_on_a_changed_or_missing_map_exit_2_in_one_line(map_file, scenario_file, tmp_path):
    data = np.load(map_file)
    arrays = {k: data[k] for k in data.files}
    arrays["cost"] = arrays["cost"] * 2  # the same arrays, other costs
    np.savez_compressed(map_file, **arrays)
    assert_error(run("plan", scenario_file, "--lambda", 1), "s.json", "m.npz", "changed since the scenario was made")
    os.remove(map_file)
    assert_error(run("simulate", scenario_file, "--agents", "sp", "--trials", 1, "--out", tmp_path / "t.csv"),
                 "s.json", "m.npz", "not found")
    assert_error(run("tune-lambda", scenario_file, "--out", tmp_path / "tune"), "s.json", "m.npz", "not found")
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "tune").exists()


def test_version_1_from_export_scenario_is_still_read(tmp_path):
    import dataclasses

    out = tmp_path / "plateau.json"
    assert_ok(run("export-scenario", "plateau", "-o", out))
    d = json.loads(out.read_text())
    assert d["version"] == 1 and "waypoints" not in d and "map" not in d
    s = Scenario.load(out)
    assert s.map_ref is None and s.waypoints == () and s.n_obstacles == 18
    assert_ok(run("plan", out, "--lambda", 1))
    dataclasses.replace(s, waypoints=(3, 1)).save(tmp_path / "w.json")  # waypoints survive version 1 too
    assert Scenario.load(tmp_path / "w.json").waypoints == (3, 1)
