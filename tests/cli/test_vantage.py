"""terrainnav vantage: the points and coverage.tif equal the library's greedy cover; bad input is one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from terrainnav.map import load_map

from .clitools import assert_error, assert_ok, listing, run


@pytest.fixture
def los_map(dem, tmp_path):
    out = tmp_path / "m.npz"
    assert_ok(run("build-graph", dem, "-o", out, "--visibility", "los", "--observer-height", 2,
                  "--max-range", 5, "--connectivity", 8, "--no-progress"))
    return out


def test_points_and_coverage(los_map, tmp_path):
    import rasterio

    from terrainnav.vantage_cover import greedy_cover

    pts = tmp_path / "out" / "points.geojson"
    pts.parent.mkdir()
    r = assert_ok(run("vantage", los_map, "--top", 3, "--min-separation", 100, "-o", pts, "--no-progress"))
    assert "3 vantage points see" in r.stdout
    doc = json.loads(pts.read_text())
    m = load_map(los_map)
    want = greedy_cover(m, 3, min_separation=100)
    props = [f["properties"] for f in doc["features"]]
    assert [p["node"] for p in props] == want.nodes and [p["gain"] for p in props] == want.gains
    assert props[-1]["covered_cells"] == want.covered
    lon, lat = doc["features"][0]["geometry"]["coordinates"]
    assert -82 < lon < -80 and 30 < lat < 40  # UTM 17N near 500000 E, 4000000 N
    with rasterio.open(pts.parent / "coverage.tif") as ds:
        grid = ds.read(1)
        assert ds.crs.to_string() == "EPSG:32617" and ds.nodata == -1
    assert np.array_equal(grid[m.terrain.valid], want.seen_by[m.terrain.valid])
    assert (grid[~m.terrain.valid] == -1).all()


def test_within(los_map, tmp_path):
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps({"type": "Polygon", "coords": "rowcol",
                                "coordinates": [[[0, 0], [0, 5], [4, 5], [4, 0], [0, 0]]]}))
    pts = tmp_path / "p.geojson"
    assert_ok(run("vantage", los_map, "--top", 2, "--within", area, "-o", pts, "--no-progress"))
    for f in json.loads(pts.read_text())["features"]:
        assert f["properties"]["row"] < 4 and f["properties"]["col"] < 5


def test_within_in_the_maps_crs(los_map, tmp_path):
    # a polygon saved by QGIS in the map's CRS carries a "crs" member; rows 1-3, columns 2-5 of the map
    t = load_map(los_map).terrain
    x0, y0 = t.transform[2], t.transform[5]
    ring = [[x0 + 60, y0 - 30], [x0 + 180, y0 - 30], [x0 + 180, y0 - 120], [x0 + 60, y0 - 120], [x0 + 60, y0 - 30]]
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps({"type": "FeatureCollection",
                                "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32617"}},
                                "features": [{"type": "Feature", "properties": {},
                                              "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    pts = tmp_path / "p.geojson"
    assert_ok(run("vantage", los_map, "--top", 3, "--within", area, "-o", pts, "--no-progress"))
    for f in json.loads(pts.read_text())["features"]:
        assert 1 <= f["properties"]["row"] <= 3 and 2 <= f["properties"]["col"] <= 5


def test_bad_input(dem, los_map, tmp_path):
    bare = tmp_path / "bare.npz"
    assert_ok(run("build-graph", dem, "-o", bare, "--visibility", "none", "--no-progress"))
    out = tmp_path / "o"
    out.mkdir()
    pts = out / "p.geojson"
    assert_error(run("vantage", bare, "-o", pts), "no visibility model", folder=out, before=[])
    n = load_map(los_map).graph.n_nodes
    assert_error(run("vantage", los_map, "--top", n + 1, "-o", pts), f"{n} nodes", folder=out, before=[])
    miss = tmp_path / "miss.geojson"
    miss.write_text(json.dumps({"type": "Polygon", "coordinates": [[[10, 10], [10, 11], [11, 11], [10, 10]]]}))
    assert_error(run("vantage", los_map, "--within", miss, "-o", pts), "holds no node", folder=out, before=[])
    assert_error(run("vantage", los_map, "--top", 0, "-o", pts), "--top", folder=out, before=[])
    assert listing(out) == []


def test_a_failed_write_leaves_neither_file(los_map, tmp_path, monkeypatch):
    import terrainnav.georef

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    out = tmp_path / "o"
    out.mkdir()
    monkeypatch.setattr(terrainnav.georef, "write_geotiff", full)  # the raster, written after the points
    assert_error(run("vantage", los_map, "--top", 2, "-o", out / "p.geojson", "--no-progress"),
                 "No space left", folder=out, before=[])
    (out / "coverage.tif").mkdir()  # refused before the counting pass, not after it
    assert_error(run("vantage", los_map, "--top", 2, "-o", out / "p.geojson", "--no-progress"),
                 "coverage.tif", folder=out, before=["coverage.tif"])


def test_fewer_points_than_asked_when_kept_apart(los_map, tmp_path):
    pts = tmp_path / "p.geojson"
    r = assert_ok(run("vantage", los_map, "--top", 3, "--min-separation", 1e6, "-o", pts, "--no-progress"))
    assert "1 vantage point sees" in r.stdout and "only 1 point is at least 1e+06 apart" in r.stderr
    assert len(json.loads(pts.read_text())["features"]) == 1


def test_progress_of_both_phases(los_map, tmp_path):
    r = assert_ok(run("vantage", los_map, "--top", 2, "-o", tmp_path / "p.geojson"))
    assert "total viewshed" in r.stderr and "greedy cover" in r.stderr and "2/2" in r.stderr
    r = assert_ok(run("vantage", los_map, "--top", 2, "-o", tmp_path / "p.geojson", "--no-progress"))
    assert r.stderr == ""
