"""terrainnav info: the summary equals the map's own numbers; --looking; damaged maps are one line."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from terrainnav.graph import grid_graph
from terrainnav.map import Map, load_map, save_map
from terrainnav.terrain import Terrain

from .clitools import assert_error, assert_ok, listing, run


def test_summary_of_a_built_map(dem, tmp_path):
    from terrainnav.dem import load_dem

    out = tmp_path / "m.npz"
    assert_ok(run("build-graph", dem, "-o", out, "--size", 8, "--connectivity", 8, "--visibility", "none"))
    t = load_dem(dem, size=8)
    g = grid_graph(t, 8, cost="tobler")
    s = json.loads(assert_ok(run("info", out, "--json")).stdout)
    assert s["grid"] == [8, 8] and s["nodes"] == g.n_nodes and s["edges"] == g.n_edges
    assert s["cost"]["min"] == pytest.approx(g.cost.min()) and s["cost"]["mean"] == pytest.approx(g.cost.mean())
    assert s["crs"] == "EPSG:32617" and s["cell_size_m"] == [45.0, 45.0]  # 12x12 crop of 30 m cells -> 8x8
    assert s["bounds"] == list(t.bounds) and s["source"] == t.source and s["visibility"] is None
    text = assert_ok(run("info", out)).stdout
    assert "8 x 8 cells" in text and "EPSG:32617" in text


def test_vantage_points_are_the_greedy_cover(dem, tmp_path):
    out = tmp_path / "v.npz"
    assert_ok(run("build-graph", dem, "-o", out, "--size", 8, "--no-progress"))
    m = load_map(out)
    s = json.loads(assert_ok(run("info", out, "--json")).stdout)
    counts = m.visibility.counts()
    assert s["visibility"]["max_visible_edges"] == counts.max()
    assert s["visibility"]["mean_visible_edges"] == pytest.approx(counts.mean())
    best = s["visibility"]["vantage_points"]
    from terrainnav.vantage_cover import greedy_cover

    c = greedy_cover(m, 10)  # the greedy cover of cells, as preview; picks adding nothing left out
    assert [p["node"] for p in best] == [v for i, v in enumerate(c.nodes) if i == 0 or c.gains[i] > 0]
    for p in best:
        assert [p["row"], p["col"]] == m.graph.node_rc[p["node"]].tolist() and p["count"] == counts[p["node"]]
        assert p["lon"] is not None and -84 < p["lon"] < -75  # UTM 17N, near its central meridian (-81)


def _greedy_edges(m, k):
    """Greedy cover of edges by plain sets: each pick the node seeing the most uncovered edges
    beyond its own incident ones (ties to the lower node id); stops when nothing is new."""
    g, vis = m.graph, m.visibility
    rows = [set(vis.row(v).tolist()) - set(g.incident_edges(v).tolist()) for v in range(g.n_nodes)]
    seen, out = set(), []
    for _ in range(k):
        gains = [len(r - seen) for r in rows]
        v = int(np.argmax(gains))
        if gains[v] == 0 and out:
            break
        out.append(v)
        seen |= set(vis.row(v).tolist())
    return out


def test_info_and_preview_list_one_ranking(map_file, dem, tmp_path):
    # without a visibility model (map_file: random rows) both fall back to the greedy cover of edges;
    # with one, both list the greedy cover of cells; never the top counts
    from terrainnav.vantage_cover import greedy_cover

    los = tmp_path / "los.npz"
    assert_ok(run("build-graph", dem, "-o", los, "--visibility", "los", "--observer-height", 2, "--max-range", 4,
                  "--no-progress"))
    for p in (map_file, los):
        m = load_map(p)
        info = [q["node"] for q in json.loads(assert_ok(run("info", p, "--json")).stdout)["visibility"]["vantage_points"]]
        prev = json.loads(assert_ok(run("preview", p, "-o", tmp_path / "v.png", "--top", 5, "--json")).stdout)
        if m.visibility_model is None:
            want = _greedy_edges(m, 10)
        else:
            c = greedy_cover(m, 10)
            want = [v for i, v in enumerate(c.nodes) if i == 0 or c.gains[i] > 0]
        top = np.lexsort((np.arange(m.graph.n_nodes), -m.visibility.counts()))[:len(want)].tolist()
        assert info == want and want != top
        assert [q["node"] for q in prev["places"]] == want[:5]


def test_lonlat_bounds_of_a_geographic_map(tmp_path, make_geotiff):
    z = np.add.outer(np.arange(5.0), np.arange(6.0))
    p = make_geotiff(tmp_path, z, crs="EPSG:4326", transform=(0.01, 0, -84.0, 0, -0.01, 36.6))
    out = tmp_path / "ll.npz"
    assert_ok(run("build-graph", p, "-o", out, "--visibility", "none"))
    s = json.loads(assert_ok(run("info", out, "--json")).stdout)
    assert s["lonlat_bounds"] == pytest.approx([-84.0, 36.55, -83.94, 36.6])


def test_looking(hills_map):
    r = assert_ok(run("info", hills_map, "--looking", "--looking-trials", 4))
    assert "does this map reward looking?" in r.stdout and "tuner:" in r.stdout
    d = json.loads(assert_ok(run("info", hills_map, "--json", "--looking", "--no-tune")).stdout)["looking"]
    assert d["tuned"] is None and d["predicted"]["gain"] >= 0 and d["obstacles"] >= 1
    assert "reward looking" not in assert_ok(run("info", hills_map)).stdout
    assert_error(run("info", hills_map, "--looking", "--start", "99,0"), "--start '99,0'", "off the map")


@pytest.fixture
def good_map(tmp_path, ramp_dem):
    t = Terrain.from_array(ramp_dem, height_range=(0, 10))
    p = tmp_path / "good.npz"
    save_map(Map(t, grid_graph(t, 4)), p)
    return p


@pytest.mark.parametrize("kind,msg", [
    ("missing", "no such map file"), ("geotiff", "not an .npz archive"), ("foreign-npz", "no 'meta'"),
    ("wrong-keys", "lacks"), ("wrong-shapes", "inconsistent"), ("pickle", "not a terrainnav map"),
])
def test_bad_map(tmp_path, make_geotiff, good_map, kind, msg):
    p = tmp_path / f"{kind}.npz"
    if kind == "geotiff":
        p = make_geotiff(tmp_path, np.ones((3, 3)), name="geotiff.npz")
    elif kind == "foreign-npz":
        np.savez(p, a=np.arange(3))
    elif kind in ("wrong-keys", "wrong-shapes", "pickle"):
        with np.load(good_map) as z:
            arrays = {k: z[k] for k in z.files}
        if kind == "wrong-keys":
            del arrays["edges"]
        elif kind == "wrong-shapes":
            arrays["cost"] = arrays["cost"][:5]
        else:
            arrays["node_rc"] = np.array([object()], dtype=object)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        p.write_bytes(buf.getvalue())
    before = listing(tmp_path)
    assert_error(run("info", p), p.name, msg, folder=tmp_path, before=before)
