"""Terrain container and georef helpers: construction, geometry, lon/lat, light import."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from terrainnav import georef
from terrainnav.terrain import Terrain


def test_from_array_normalises_and_keeps_metres(pit_dem):
    t = Terrain.from_array(pit_dem, height_range=(0, 10), cell_size=(30, 30))
    assert t.heights.min() == 0.0 and t.heights.max() == 10.0
    np.testing.assert_array_equal(t.elevation, pit_dem)
    lo, hi = pit_dem.min(), pit_dem.max()
    np.testing.assert_allclose(t.heights, (pit_dem - lo) / (hi - lo) * 10)
    assert t.cell_size == (30.0, 30.0) and t.height_range == (0.0, 10.0)


def test_from_array_nodata_and_no_mutation(hole_dem):
    before = hole_dem.copy()
    extra = np.ones(hole_dem.shape, bool)
    extra[5, 0] = False
    t = Terrain.from_array(hole_dem, valid=extra, height_range=(0, 10))
    np.testing.assert_array_equal(hole_dem, before)  # caller's array untouched
    want = np.isfinite(before) & extra
    np.testing.assert_array_equal(t.valid, want)
    assert np.isnan(t.heights[~want]).all() and np.isnan(t.elevation[~want]).all()
    assert t.heights[want].min() == 0 and t.heights[want].max() == 10
    with pytest.raises(ValueError):
        t.heights[0, 0] = 1.0  # read-only


@pytest.mark.parametrize("kwargs,msg", [
    ({"heights": np.full((3, 3), np.nan)}, "no valid cell"),
    ({"heights": np.ones((3, 3)), "height_range": (0, 10)}, "flat"),
    ({"heights": np.arange(9.0).reshape(3, 3), "cell_size": (0, 1)}, "cell_size"),
    ({"heights": np.arange(9.0).reshape(3, 3), "valid": np.ones((2, 2), bool)}, "valid has shape"),
    ({"heights": np.arange(9.0)}, "2-D"),
])
def test_from_array_bad_input(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        Terrain.from_array(**kwargs)


@pytest.mark.parametrize("transform", [
    (30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0),   # north up
    (10.0, 2.0, 100.0, -3.0, -12.0, 900.0),          # rotated / sheared
])
def test_xy_rowcol_round_trip(transform, rng):
    t = Terrain.from_array(rng.normal(size=(7, 9)), transform=transform)
    rows = rng.integers(0, 7, 50)
    cols = rng.integers(0, 9, 50)
    x, y = t.xy(rows, cols)
    r2, c2 = t.rowcol(x, y)
    np.testing.assert_array_equal(r2, rows)
    np.testing.assert_array_equal(c2, cols)


def test_bounds_north_up():
    t = Terrain.from_array(np.arange(12.0).reshape(3, 4), transform=(30.0, 0, 1000.0, 0, -30.0, 5000.0))
    assert t.bounds == (1000.0, 5000.0 - 90, 1000.0 + 120, 5000.0)
    assert t.xy(0, 0) == (1015.0, 4985.0)


def test_lonlat_passthrough_and_utm():
    lon, lat = georef.to_lonlat("EPSG:4326", [-84.2], [36.6])
    assert lon[0] == -84.2 and lat[0] == 36.6
    # UTM 17N: the central meridian is -81 degrees; the equator is northing 0.
    lon, lat = georef.to_lonlat("EPSG:32617", [500000.0], [0.0])
    assert lon[0] == pytest.approx(-81.0, abs=1e-9) and lat[0] == pytest.approx(0.0, abs=1e-9)
    # 1 degree of latitude along the central meridian is ~110.6 km of northing near the equator (k0=0.9996).
    x, y = georef.from_lonlat("EPSG:32617", [-81.0], [1.0])
    assert x[0] == pytest.approx(500000.0, abs=1e-6) and y[0] == pytest.approx(110574 * 0.9996, rel=1e-4)


def test_lonlat_round_trip(rng):
    lons = rng.uniform(-84, -78, 20)
    lats = rng.uniform(30, 45, 20)
    x, y = georef.from_lonlat("EPSG:32617", lons, lats)
    lo2, la2 = georef.to_lonlat("EPSG:32617", x, y)
    np.testing.assert_allclose(lo2, lons, atol=1e-9)
    np.testing.assert_allclose(la2, lats, atol=1e-9)


def test_georef_errors():
    with pytest.raises(ValueError, match="no CRS"):
        georef.to_lonlat(None, [0], [0])
    with pytest.raises(ValueError, match="latitude"):
        georef.from_lonlat("EPSG:4326", [0], [95])
    with pytest.raises(ValueError, match="not a CRS"):
        georef.is_geographic("EPSG:999999")


def test_cell_lonlat_and_lonlat_bounds():
    t = Terrain.from_array(np.arange(12.0).reshape(3, 4), crs="EPSG:4326",
                           transform=(0.5, 0, 10.0, 0, -0.5, 50.0))
    lon, lat = georef.cell_lonlat(t, [0, 2], [0, 3])
    np.testing.assert_allclose(lon, [10.25, 11.75])
    np.testing.assert_allclose(lat, [49.75, 48.75])
    assert georef.lonlat_bounds(t) == (10.0, 48.5, 12.0, 50.0)


def test_import_is_light():
    code = ("import sys, terrainnav; "
            "heavy = [m for m in ('rasterio', 'matplotlib', 'networkx') if m in sys.modules]; "
            "terrainnav.Terrain; terrainnav.grid_graph; "
            "heavy += [m for m in ('rasterio', 'matplotlib') if m in sys.modules]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
