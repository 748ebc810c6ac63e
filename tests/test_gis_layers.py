"""GIS layers: Horn slope against a cell-by-cell computation and a tilted plane; GeoTIFFs read back."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner

from terrainnav.cli.main import cli
from terrainnav.errors import InvalidParameterError
from terrainnav.graph import grid_graph
from terrainnav.layers import horn_slope, write_layers
from terrainnav.map import Map, save_map
from terrainnav.terrain import Terrain
from terrainnav.visibility import Visibility

UTM = (30.0, 0.0, 500000.0, 0.0, -20.0, 4000000.0)  # 20 m rows, 30 m columns


def horn_by_hand(z, valid, row_m, col_m):
    """gdaldem's Horn slope, one cell at a time; a missing neighbour takes the centre value."""
    h, w = z.shape
    out = np.full((h, w), np.nan)
    for r in range(h):
        for c in range(w):
            if not valid[r, c]:
                continue

            def v(dr, dc):
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and valid[rr, cc]:
                    return z[rr, cc]
                return z[r, c]

            a, b, cc_ = v(-1, -1), v(-1, 0), v(-1, 1)
            d, f = v(0, -1), v(0, 1)
            g, hh, i = v(1, -1), v(1, 0), v(1, 1)
            dx = ((cc_ + 2 * f + i) - (a + 2 * d + g)) / (8 * col_m)
            dy = ((g + 2 * hh + i) - (a + 2 * b + cc_)) / (8 * row_m)
            out[r, c] = math.degrees(math.atan(math.sqrt(dx * dx + dy * dy)))
    return out


def test_horn_slope_matches_a_cell_by_cell_computation():
    rng = np.random.default_rng(7)
    z = np.cumsum(rng.normal(0, 5, (9, 12)), axis=0) + 300
    valid = np.ones(z.shape, bool)
    valid[4, 6] = valid[0, 3] = False
    got = horn_slope(np.where(valid, z, np.nan), valid, (20.0, 30.0))
    want = horn_by_hand(z, valid, 20.0, 30.0)
    np.testing.assert_allclose(got, want, rtol=1e-12, equal_nan=True)


def test_horn_slope_of_a_tilted_plane_is_analytic():
    r, c = np.mgrid[0:6, 0:7]
    z = 100 + 0.3 * (c * 30.0) - 0.4 * (r * 20.0)  # rises 0.3 per metre east, 0.4 per metre north
    got = horn_slope(z, np.ones(z.shape, bool), (20.0, 30.0))
    np.testing.assert_allclose(got[1:-1, 1:-1], math.degrees(math.atan(0.5)), rtol=1e-12)
    assert np.all(got[0] < math.degrees(math.atan(0.5)))  # edges: the missing row takes the centre's height


@pytest.fixture
def map_file(tmp_path):
    rng = np.random.default_rng(1)
    z = np.add.outer(np.arange(8.0) * 3, np.arange(10.0) * 5) + rng.random((8, 10)) * 4 + 200
    z[3, 3] = np.nan
    t = Terrain.from_array(z, cell_size=(20.0, 30.0), transform=UTM, crs="EPSG:32617")
    g = grid_graph(t, 8, cost="tobler")
    vis = Visibility.from_lists(g, [rng.choice(g.n_edges, size=5, replace=False) for _ in range(g.n_nodes)])
    p = tmp_path / "m.npz"
    save_map(Map(t, g, vis, {"cost": "tobler"}), p)
    return p, t, g, vis


def test_layers_on_the_maps_grid_and_crs(map_file, tmp_path):
    p, t, g, vis = map_file
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(tmp_path / "gis")])
    assert res.exit_code == 0, res.output
    names = sorted(x.name for x in (tmp_path / "gis").iterdir())
    assert names == ["cost.tif", "elevation.tif", "slope.tif", "visible.tif"]
    read = {}
    for n in names:
        with rasterio.open(tmp_path / "gis" / n) as ds:
            assert ds.crs.to_epsg() == 32617 and tuple(ds.transform)[:6] == UTM and ds.shape == t.shape
            read[n] = ds.read(1, masked=True)
    elev = read["elevation.tif"]
    assert elev.mask[3, 3] and np.allclose(elev.filled(np.nan)[t.valid], t.elevation[t.valid], atol=1e-4)
    slope = read["slope.tif"].filled(np.nan)
    np.testing.assert_allclose(slope, horn_by_hand(t.elevation, t.valid, 20.0, 30.0), rtol=1e-5, equal_nan=True)
    cost = read["cost.tif"]
    rc = g.node_rc
    for v in (0, 17, g.n_nodes - 1):
        k = slice(g.indptr[v], g.indptr[v + 1])
        assert cost[rc[v, 0], rc[v, 1]] == pytest.approx(g.cost[k].mean(), rel=1e-6)
    visible = read["visible.tif"]
    assert visible.mask[3, 3]
    assert visible[rc[:, 0], rc[:, 1]].tolist() == vis.counts().tolist()


def test_layers_all_or_none(map_file, tmp_path):
    p, *_ = map_file
    out = tmp_path / "gis"
    out.mkdir()
    (out / "slope.tif").mkdir()  # a folder where a layer goes
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(out)])
    assert res.exit_code == 2 and "slope.tif" in res.output
    assert sorted(x.name for x in out.iterdir()) == ["slope.tif"]


def test_layers_need_a_transform(tmp_path):
    t = Terrain.from_array(np.arange(12.0).reshape(3, 4))
    g = grid_graph(t, 4)
    with pytest.raises(InvalidParameterError, match="georeferenced"):
        write_layers(Map(t, g), tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_visible_cells_is_the_total_viewshed(tmp_path):
    from terrainnav.coverage import visible_cell_counts
    from terrainnav.visibility import VisibilityModel, viewshed

    rng = np.random.default_rng(5)
    z = 200 + rng.normal(size=(7, 9)).cumsum(axis=0) * 4
    z[2, 2] = np.nan
    t = Terrain.from_array(z, cell_size=(20.0, 30.0), transform=UTM, crs="EPSG:32617")
    model = VisibilityModel("los", observer_height=2.0, max_range=100.0, range_units="m")
    m = Map(t, grid_graph(t, 8), visibility_model=model)
    p = tmp_path / "m.npz"
    save_map(m, p)
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(tmp_path / "gis"), "--no-progress"])
    assert res.exit_code == 0, res.output
    with rasterio.open(tmp_path / "gis" / "visible_cells.tif") as ds:
        cells = ds.read(1, masked=True)
        assert ds.crs.to_epsg() == 32617 and tuple(ds.transform)[:6] == UTM
    rc = m.graph.node_rc
    h = np.where(t.valid, t.elevation, np.nan)
    want = [viewshed(h, r, c, cell_size=t.cell_size, **model.build_kwargs()).sum() for r, c in rc]
    assert cells[rc[:, 0], rc[:, 1]].tolist() == want == visible_cell_counts(m).tolist()
    assert cells.mask[2, 2]


# -- visible_cells.tif against the oracle: every node's own viewshed, summed -----------------
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@st.composite
def visibility_maps(draw):
    """A small georeferenced map with nodata, and a visibility model: both kinds, equal and unequal
    heights, ranges in cells and in metres, curvature on cells large enough for it to hide a cell."""
    from terrainnav.visibility import VisibilityModel

    H, W = draw(st.integers(1, 6)), draw(st.integers(2, 7))
    z = np.array(draw(st.lists(st.integers(0, 6), min_size=H * W, max_size=H * W)), dtype=np.float64).reshape(H, W)
    if draw(st.booleans()):
        z[np.array(draw(st.lists(st.booleans(), min_size=H * W, max_size=H * W))).reshape(H, W)] = np.nan
    if not np.isfinite(z).any():
        z[0, 0] = 2.0
    cs = draw(st.sampled_from([30.0, 90.0, 1000.0]))  # at 1 km cells the curvature drop over 4 km is ~1 m
    t = Terrain.from_array(z * draw(st.sampled_from([1.0, 0.3])), cell_size=(cs, cs), crs="EPSG:32617",
                           transform=(cs, 0.0, 500000.0, 0.0, -cs, 4000000.0))
    kind = draw(st.sampled_from(["los", "gate"]))
    oh = draw(st.sampled_from([0.0, 0.5, 2.0]))
    units = draw(st.sampled_from(["cells", "m"]))
    rng = draw(st.sampled_from([None, 1.5, 3.0]))
    if rng is not None and units == "m":
        rng *= cs
    if kind == "gate":
        model = VisibilityModel("gate", observer_height=oh, max_range=rng, range_units=units)
    else:
        model = VisibilityModel("los", observer_height=oh, target_height=draw(st.sampled_from([0.0, oh, 1.0])),
                                max_range=rng, range_units=units, curvature=draw(st.booleans()))
    return Map(t, grid_graph(t, draw(st.sampled_from([4, 8]))), visibility_model=model)


@settings(max_examples=40, deadline=None)
@given(visibility_maps())
def test_visible_cells_tif_is_the_sum_of_viewsheds(tmp_path_factory, m):
    from terrainnav.visibility import viewshed

    out = tmp_path_factory.mktemp("gis")
    write_layers(m, out, layers=("visible_cells",))
    t = m.terrain
    with rasterio.open(out / "visible_cells.tif") as ds:
        got = ds.read(1)
        assert ds.crs.to_epsg() == 32617 and tuple(ds.transform)[:6] == t.transform
        assert ds.nodata == -1 and ds.dtypes[0] == "int32" and ds.shape == t.shape
    h = np.where(t.valid, t.elevation, np.nan)
    want = np.full(t.shape, -1)
    for r, c in m.graph.node_rc:
        want[r, c] = viewshed(h, r, c, cell_size=t.cell_size, **m.visibility_model.build_kwargs()).sum()
    assert np.array_equal(got, want)


def test_visible_cells_do_not_depend_on_the_thread_count(tmp_path):
    # the command itself, in fresh processes pinned to 1 and to 3 numba threads
    import os
    import subprocess
    import sys

    from terrainnav.visibility import VisibilityModel

    rng = np.random.default_rng(9)
    z = 300 + rng.normal(size=(23, 31)).cumsum(axis=0).cumsum(axis=1)
    z[4:6, 7:9] = np.nan
    t = Terrain.from_array(z, cell_size=(30.0, 30.0), crs="EPSG:32617", transform=(30.0, 0, 500000.0, 0, -30.0, 4e6))
    grids = {}
    for kind in ("los", "gate"):
        p = tmp_path / f"{kind}.npz"
        save_map(Map(t, grid_graph(t, 8), visibility_model=VisibilityModel(kind, observer_height=3.0)), p)
        for n in (1, 3):
            env = {**os.environ, "NUMBA_NUM_THREADS": str(n)}
            out = tmp_path / f"{kind}{n}"
            subprocess.run([sys.executable, "-m", "terrainnav.cli.main", "layers", str(p), "-o", str(out),
                            "--no-progress"], check=True, env=env, capture_output=True)
            with rasterio.open(out / "visible_cells.tif") as ds:
                grids[kind, n] = ds.read(1)
        assert np.array_equal(grids[kind, 1], grids[kind, 3])


def test_the_folder_is_checked_before_the_counting_pass(tmp_path, monkeypatch):
    import terrainnav.coverage
    from terrainnav.visibility import VisibilityModel

    t = Terrain.from_array(np.arange(12.0).reshape(3, 4), transform=UTM, crs="EPSG:32617")
    p = tmp_path / "m.npz"
    save_map(Map(t, grid_graph(t, 4), visibility_model=VisibilityModel("los")), p)

    def never(*a, **k):
        raise AssertionError("counted before the folder was checked")

    monkeypatch.setattr(terrainnav.coverage, "visible_cell_counts", never)
    out = tmp_path / "gis"
    out.mkdir()
    (out / "visible_cells.tif").mkdir()
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(out), "--no-progress"])
    assert res.exit_code == 2 and "visible_cells.tif" in res.output
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(tmp_path / "no" / "gis"), "--no-progress"])
    assert res.exit_code == 2 and "parent folder" in res.output and not (tmp_path / "no").exists()


def test_a_missing_layer_is_named(tmp_path):
    t = Terrain.from_array(np.arange(12.0).reshape(3, 4), transform=UTM, crs="EPSG:32617")
    p = tmp_path / "m.npz"
    save_map(Map(t, grid_graph(t, 4)), p)
    res = CliRunner().invoke(cli, ["layers", str(p), "-o", str(tmp_path / "gis")])
    assert res.exit_code == 0
    assert sorted(x.name for x in (tmp_path / "gis").iterdir()) == ["cost.tif", "elevation.tif", "slope.tif"]
    assert "no visible.tif: the map has no visibility" in res.output
    assert "no visible_cells.tif: the map has no visibility model" in res.output
