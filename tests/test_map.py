"""Map files: exact round trip, and every kind of foreign or damaged file refused."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from terrainnav.errors import InvalidMapError
from terrainnav.graph import grid_graph
from terrainnav.map import Map, load_map, save_map
from terrainnav.terrain import Terrain
from terrainnav.visibility import Visibility


@pytest.fixture
def small_map(hole_dem):
    t = Terrain.from_array(hole_dem, height_range=(0, 10), cell_size=(30.0, 25.0), crs="EPSG:32617",
                           transform=(25.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0), source="hole.tif (band 1)")
    g = grid_graph(t, 8)
    lists = [np.arange(i % 5, g.n_edges, 7) for i in range(g.n_nodes)]
    vis = Visibility.from_lists(g, lists, meta={"model": "gate", "observer_height": 0.0})
    return Map(t, g, vis, {"connectivity": 8, "cost": "slope"})


def assert_same_map(a, b):
    for name in ("heights", "valid", "elevation"):
        x, y = getattr(a.terrain, name), getattr(b.terrain, name)
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x, y)
    for name in ("cell_size", "transform", "crs", "height_range", "source", "meta"):
        assert getattr(a.terrain, name) == getattr(b.terrain, name), name
    for name in ("indptr", "indices", "cost", "edge_id", "edges", "node_rc"):
        x, y = getattr(a.graph, name), getattr(b.graph, name)
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y, err_msg=name)
    assert a.graph.grid_shape == b.graph.grid_shape
    assert a.meta == b.meta
    if a.visibility is None:
        assert b.visibility is None
    else:
        assert b.visibility.meta == a.visibility.meta
        for v in range(a.graph.n_nodes):
            np.testing.assert_array_equal(a.visibility.row(v), b.visibility.row(v))


def test_round_trip_exact(small_map, tmp_path):
    p = tmp_path / "m.npz"
    save_map(small_map, p)
    assert_same_map(small_map, load_map(p))
    assert [f.name for f in tmp_path.iterdir()] == ["m.npz"]


def test_round_trip_without_visibility_or_georef(ramp_dem, tmp_path):
    t = Terrain.from_array(ramp_dem)
    m = Map(t, grid_graph(t, 4))
    save_map(m, tmp_path / "plain.npz")
    assert_same_map(m, load_map(tmp_path / "plain.npz"))


def test_round_trip_of_a_loaded_dem(tmp_path, make_geotiff, pit_dem):
    from terrainnav.dem import load_dem

    t = load_dem(make_geotiff(tmp_path, pit_dem), size=4)
    m = Map(t, grid_graph(t, 8))
    save_map(m, tmp_path / "pit.npz")
    assert_same_map(m, load_map(tmp_path / "pit.npz"))


def test_missing_folder_leaves_nothing(small_map, tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        save_map(small_map, tmp_path / "nope" / "m.npz")
    assert list(tmp_path.iterdir()) == []


def _write_npz(path, **arrays):
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def _rewrite(src, dst, drop=(), replace=None):
    """Copy map ``src`` to ``dst`` dropping / replacing entries."""
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k not in drop}
    arrays.update(replace or {})
    return _write_npz(dst, **arrays)


def _meta(path):
    with np.load(path) as z:
        return json.loads(str(z["meta"][()]))


BAD = {
    "missing": "no such map file",
    "text": "not a (readable|terrainnav) map",
    "zip-not-npz": "not a readable map|not a terrainnav map",
    "truncated": "not a readable map",
    "no-meta": "no 'meta'",
    "other-format": "format is 'something-else'",
    "other-version": "unsupported map version 99",
    "missing-key": "lacks cost",
    "wrong-shape": "inconsistent",
    "wrong-grid": "does not match",
    "pickle": "not a terrainnav map",
    "meta-not-json": "not a (readable|terrainnav) map",
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_foreign_and_damaged_files(kind, small_map, tmp_path):
    good = tmp_path / "good.npz"
    save_map(small_map, good)
    p = tmp_path / f"bad-{kind}.npz"
    if kind == "text":
        p.write_text("hello")
    elif kind == "zip-not-npz":
        with zipfile.ZipFile(p, "w") as zf:
            zf.writestr("readme.txt", "hi")
    elif kind == "truncated":
        b = good.read_bytes()
        p.write_bytes(b[: len(b) // 2])
    elif kind == "no-meta":
        _rewrite(good, p, drop=("meta",))
    elif kind in ("other-format", "other-version"):
        meta = _meta(good)
        meta["format" if kind == "other-format" else "version"] = "something-else" if kind == "other-format" else 99
        _rewrite(good, p, replace={"meta": np.array(json.dumps(meta))})
    elif kind == "missing-key":
        _rewrite(good, p, drop=("cost",))
    elif kind == "wrong-shape":
        with np.load(good) as z:
            _rewrite(good, p, replace={"indptr": z["indptr"][:-3]})
    elif kind == "wrong-grid":
        meta = _meta(good)
        meta["graph"]["grid_shape"] = [3, 3]
        _rewrite(good, p, replace={"meta": np.array(json.dumps(meta))})
    elif kind == "pickle":
        with np.load(good) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["cost"] = np.array([{"evil": 1}], dtype=object)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        p.write_bytes(buf.getvalue())
    elif kind == "meta-not-json":
        _rewrite(good, p, replace={"meta": np.array("{not json")})
    with pytest.raises(InvalidMapError, match=BAD[kind]) as e:
        load_map(p)
    assert str(p) in str(e.value)
