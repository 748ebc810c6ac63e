"""DEMs over HTTP (and S3) from a real server on loopback: the same grid as the local file, from a part of its bytes."""

from __future__ import annotations

import numpy as np
import pytest

from terrainnav.dem import load_dem
from terrainnav.errors import InvalidDEMError, InvalidParameterError
from terrainnav.regrid import load_dem_metric

NAME = "jacksboro_cog.tif"
#: A box of about 4 x 4 km in the middle of the Jacksboro DEM (lon/lat).
SMALL_BOX = (-84.26, 36.58, -84.22, 36.61)


def _same(a, b):
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_array_equal(a.elevation, b.elevation)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert a.transform == b.transform and a.crs == b.crs and a.cell_size == b.cell_size


def test_url_reads_the_same_grid_as_the_local_file(loopback, jacksboro_cog):
    _same(load_dem(loopback.url(NAME)), load_dem(jacksboro_cog))


@pytest.mark.parametrize("box", [SMALL_BOX, (-84.5, 36.4, -84.3, 36.5), (-84.2, 36.7, -84.0, 36.8)])
def test_bbox_over_http_gives_the_local_map(loopback, jacksboro_cog, box):
    """Boxes inside and over the edges of the DEM: the same cells, transform and cell size."""
    remote = load_dem_metric(loopback.url(NAME), bbox=box, height_range=None)
    local = load_dem_metric(jacksboro_cog, bbox=box, height_range=None)
    _same(remote, local)
    assert remote.meta["window"] == local.meta["window"]


def test_small_bbox_reads_a_small_part_of_the_file(loopback, jacksboro_cog):
    size = jacksboro_cog.stat().st_size
    t = load_dem_metric(loopback.url(NAME), bbox=SMALL_BOX)
    assert t.shape[0] * t.shape[1] < 0.02 * 344 * 403
    sent = loopback.bytes_sent(NAME)
    assert 0 < sent < 0.35 * size, (sent, size)
    assert any(status and status.startswith("bytes=") for _, _, status in loopback.requests)


def test_size_reads_an_overview_not_the_full_raster(loopback, jacksboro_cog):
    """size=(43, 50) is the third overview (1/8) itself: the same values as reading that level, for its bytes."""
    import rasterio

    t = load_dem(loopback.url(NAME), size=(43, 50), height_range=None)
    sent_overview = loopback.bytes_sent(NAME)
    with rasterio.open(jacksboro_cog, overview_level=2) as ods:
        band = ods.read(1, masked=True)
    oracle = np.where(np.ma.getmaskarray(band), np.nan, np.ma.getdata(band).astype(float))
    np.testing.assert_array_equal(t.elevation, oracle)
    assert t.meta["overview"]["shape"] == [43, 50]
    loopback.reset_counts()
    full = load_dem(loopback.url(NAME), size=(43, 50), height_range=None, overviews=False)
    sent_full = loopback.bytes_sent(NAME)
    assert sent_overview < 0.5 * sent_full, (sent_overview, sent_full)
    assert "overview" not in full.meta
    relief = np.nanmax(full.elevation) - np.nanmin(full.elevation)
    assert np.nanmean(np.abs(t.elevation - full.elevation)) < 0.03 * relief


def test_size_from_an_overview_keeps_the_grid_of_the_full_resolution_read(loopback, jacksboro_cog):
    """size=64 crops and resamples as from full resolution: same transform, cells and validity; close heights."""
    a = load_dem(loopback.url(NAME), size=64, height_range=None)
    b = load_dem(jacksboro_cog, size=64, height_range=None, overviews=False)
    assert a.transform == b.transform and a.cell_size == b.cell_size and a.meta["crop"] == b.meta["crop"]
    np.testing.assert_array_equal(a.valid, b.valid)
    relief = np.nanmax(b.elevation) - np.nanmin(b.elevation)
    assert np.nanmean(np.abs(a.elevation - b.elevation)) < 0.03 * relief


def test_overview_weights_are_the_overlaps():
    """Each output cell's weights sum to its length in overview cells and cover exactly its span."""
    from fractions import Fraction

    from terrainnav._dem_read import _axis

    lo, length, n_out, n_px = 7.25, 22.5, 6, 40
    j0, j1, w = _axis(n_out, lo, length, n_px, "average")
    for i in range(n_out):
        a = Fraction(lo) + Fraction(length) * i / n_out
        b = Fraction(lo) + Fraction(length) * (i + 1) / n_out
        for k, j in enumerate(range(j0, j1)):
            want = max(Fraction(0), min(b, Fraction(j + 1)) - max(a, Fraction(j)))
            assert w[i, k] == pytest.approx(float(want), abs=1e-12)


def test_s3_url_through_vsis3(loopback, jacksboro_cog):
    """``s3://bucket/key`` goes through GDAL's /vsis3/ (here pointed at the loopback server)."""
    _same(load_dem_metric(f"s3://bucket/{NAME}", bbox=SMALL_BOX), load_dem_metric(jacksboro_cog, bbox=SMALL_BOX))


def test_missing_url_is_one_line_naming_it(loopback):
    url = loopback.url("nothing.tif")
    with pytest.raises(InvalidDEMError, match="nothing.tif") as e:
        load_dem(url)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("box, needle", [((-80.0, 30.0, -79.0, 31.0), "holds no two cells"),
                                         ((-84.2, 36.6, -84.3, 36.7), "west must be below east"),
                                         ((float("nan"), 36.6, -84.2, 36.7), "four numbers")])
def test_bad_bbox_on_a_url(loopback, box, needle):
    with pytest.raises((InvalidDEMError, InvalidParameterError), match=needle):
        load_dem_metric(loopback.url(NAME), bbox=box)


def test_build_graph_from_a_url_with_bbox_writes_the_local_map(loopback, jacksboro_cog, tmp_path):
    from terrainnav.map import load_map

    from cli.clitools import assert_error, assert_ok, listing, run

    box = ",".join(str(v) for v in SMALL_BOX)
    assert_ok(run("build-graph", loopback.url(NAME), "--bbox", box, "-o", tmp_path / "r.npz", "--no-progress"))
    assert_ok(run("build-graph", jacksboro_cog, "--bbox", box, "-o", tmp_path / "l.npz", "--no-progress"))
    r, l = load_map(tmp_path / "r.npz"), load_map(tmp_path / "l.npz")
    _same(r.terrain, l.terrain)
    np.testing.assert_array_equal(r.graph.cost, l.graph.cost)
    before = listing(tmp_path)
    res = run("build-graph", loopback.url(NAME), "--bbox", "-80,30,-79,31", "-o", tmp_path / "x.npz")
    assert_error(res, "holds no two cells", folder=tmp_path, before=before)
    res = run("build-graph", loopback.url("gone.tif"), "-o", tmp_path / "x.npz")
    assert_error(res, "gone.tif", folder=tmp_path, before=before)


def test_small_bbox_of_a_large_cog_reads_a_few_percent_of_it(loopback, tmp_path):
    """A 1024 x 1024 float32 COG (256 x 256 tiles): a 40-cell box reads one tile's worth, not the file."""
    import rasterio
    from rasterio.shutil import copy as raster_copy
    from rasterio.transform import Affine

    rng = np.random.default_rng(3)
    z = (300 + np.cumsum(rng.normal(0, 1, (1024, 1024)), axis=0)).astype("float32")
    plain = tmp_path / "plain.tif"
    prof = {"driver": "GTiff", "width": 1024, "height": 1024, "count": 1, "dtype": "float32", "crs": "EPSG:4326",
            "transform": Affine(1 / 3600, 0, 10.0, 0, -1 / 3600, 47.0)}
    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        with rasterio.open(plain, "w", **prof) as ds:
            ds.write(z, 1)
        raster_copy(plain, loopback.root / "big.tif", driver="COG", blocksize=256, compress="deflate")
    size = (loopback.root / "big.tif").stat().st_size
    box = (10.0 + 300 / 3600, 47.0 - 340 / 3600, 10.0 + 340 / 3600, 47.0 - 300 / 3600)  # inside one of 16 tiles
    remote = load_dem_metric(loopback.url("big.tif"), bbox=box, height_range=None)
    sent = loopback.bytes_sent("big.tif")
    assert remote.shape == (40, 40)
    np.testing.assert_array_equal(remote.elevation, z[300:340, 300:340])
    _same(remote, load_dem_metric(loopback.root / "big.tif", bbox=box, height_range=None))
    assert sent < 0.1 * size, (sent, size)  # measured: 5.5 % (the tile, and the header)
