"""``info`` and ``preview`` of a DEM (a file or a URL on loopback) instead of a map file, with --bbox and --size."""

from __future__ import annotations

import json

import pytest

from .clitools import assert_error, assert_ok, listing, run

NAME = "jacksboro_cog.tif"
BOX = "-84.26,36.58,-84.22,36.61"


def test_info_of_a_dem_url_matches_the_local_file(loopback, jacksboro_cog):
    r = json.loads(assert_ok(run("info", loopback.url(NAME), "--json", "--bbox", BOX, "--size", 16)).stdout)
    l = json.loads(assert_ok(run("info", jacksboro_cog, "--json", "--bbox", BOX, "--size", 16)).stdout)
    assert r["remote"] and not l["remote"]
    for k in ("shape", "crs", "transform", "overviews", "window", "overview", "lonlat_bounds", "layout"):
        assert r[k] == l[k], k
    assert r["shape"] == [344, 403] and r["overviews"] == [2, 4, 8] and r["layout"] == "COG"
    assert r["window"]["shape"] == [37, 49] and r["overview"]["shape"] == [172, 201]
    assert r["window"]["blocks"] < r["window"]["blocks_total"]
    text = assert_ok(run("info", loopback.url(NAME), "--bbox", BOX)).stdout
    assert "344 x 403 cells" in text and "cloud-optimised" in text and "rows 147:184" in text


def test_info_of_a_plain_geotiff(jacksboro_path):
    text = assert_ok(run("info", jacksboro_path)).stdout
    assert "overviews none" in text and "lon -84.41375..-84.07792" in text


def test_preview_of_a_dem_url_is_the_preview_of_its_map(loopback, jacksboro_cog, tmp_path):
    r = assert_ok(run("preview", loopback.url(NAME), "--bbox", "-84.3,36.5,-84.2,36.65", "--size", 24,
                      "-o", tmp_path / "r.png", "--json"))
    assert_ok(run("build-graph", jacksboro_cog, "--bbox", "-84.3,36.5,-84.2,36.65", "--size", 24,
                  "-o", tmp_path / "l.npz", "--no-progress"))
    l = assert_ok(run("preview", tmp_path / "l.npz", "-o", tmp_path / "l.png", "--json"))
    a, b = json.loads(r.stdout), json.loads(l.stdout)
    assert a["places"] == b["places"] and a["far_median"] == b["far_median"]
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("command", ["info", "preview"])
@pytest.mark.parametrize("box, needle", [("-80,30,-79,31", "holds no two cells"),
                                         ("-84.2,36.6,-84.3,36.7", "west must be below east"),
                                         ("-84.3,nan,-84.2,36.7", "not a finite number")])
def test_bad_bbox_on_a_dem_url(loopback, tmp_path, monkeypatch, command, box, needle):
    monkeypatch.chdir(tmp_path)
    before = listing(tmp_path)
    extra = ["-o", tmp_path / "v.png"] if command == "preview" else []
    assert_error(run(command, loopback.url(NAME), "--bbox", box, *extra), needle, folder=tmp_path, before=before)


@pytest.mark.parametrize("command", ["info", "preview"])
def test_dem_options_on_a_map_and_looking_on_a_dem(map_file, dem, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    before = listing(tmp_path)
    extra = ["-o", tmp_path / "v.png"] if command == "preview" else []
    assert_error(run(command, map_file, "--bbox", BOX, *extra), "--bbox reads part of a DEM", folder=tmp_path,
                 before=before)
    if command == "info":
        assert_error(run(command, dem, "--looking"), "--looking needs a map file", folder=tmp_path, before=before)
    assert_error(run(command, dem, "--size", 500, *extra), "larger than", folder=tmp_path, before=before)


def test_export_scenario_terrain_from_a_dem_url_is_the_local_files_scenario(loopback, jacksboro_cog, tmp_path):
    for name, dem in (("r", loopback.url(NAME)), ("l", jacksboro_cog)):
        assert_ok(run("export-scenario", "terrain", "--dem", dem, "--size", 16, "-o", tmp_path / f"{name}.json"))
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("r", "l"))
    a.pop("meta", None), b.pop("meta", None)
    assert a == b
