"""Shared fixtures: tiny synthetic DEMs, a GeoTIFF factory, a CLI runner, an rng.

Synthetic DEM arrays (float64, metres, small enough to check by hand):

- ``flat_dem``    5x5, every cell 100 m
- ``ramp_dem``    5x6, rises 10 m per column eastwards
- ``ridge_dem``   7x7, a north-south ridge along the middle column
- ``pit_dem``     5x5, a cone-shaped pit with its bottom in the centre
- ``hole_dem``    6x6 ramp with a 2x2 NaN hole (nodata) and one NaN corner

``make_geotiff(tmp_path, array, ...)`` writes any array as a GeoTIFF (or any
GDAL driver) and returns its path.  No global random seed: tests that draw
take the ``rng`` fixture or build their own ``numpy.random.default_rng``.
"""

from __future__ import annotations

import numpy as np
import pytest

#: Default georeferencing of ``make_geotiff``: UTM 17N, 30 m cells, north up.
UTM_TRANSFORM = (30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0)


def _flat():
    return np.full((5, 5), 100.0)


def _ramp():
    return np.tile(np.arange(6, dtype=np.float64) * 10.0, (5, 1)) + 200.0


def _ridge():
    c = np.arange(7)
    return np.tile(300.0 - 20.0 * np.abs(c - 3), (7, 1))


def _pit():
    r, c = np.mgrid[0:5, 0:5]
    return 50.0 + 10.0 * np.hypot(r - 2, c - 2)


def _hole():
    z = np.add.outer(np.arange(6.0), np.arange(6.0)) * 5.0
    z[2:4, 2:4] = np.nan
    z[0, 5] = np.nan
    return z


SYNTHETIC = {"flat": _flat, "ramp": _ramp, "ridge": _ridge, "pit": _pit, "hole": _hole}


@pytest.fixture
def flat_dem():
    return _flat()


@pytest.fixture
def ramp_dem():
    return _ramp()


@pytest.fixture
def ridge_dem():
    return _ridge()


@pytest.fixture
def pit_dem():
    return _pit()


@pytest.fixture
def hole_dem():
    return _hole()


@pytest.fixture(params=sorted(SYNTHETIC))
def synthetic_dem(request):
    """Each synthetic DEM in turn: ``(name, array)``."""
    return request.param, SYNTHETIC[request.param]()


def write_raster(path, array, *, crs="EPSG:32617", transform=UTM_TRANSFORM, nodata=None,
                 driver="GTiff", dtype=None, **profile):
    """Write a 2-D array (one band) or a 3-D ``(bands, H, W)`` array with rasterio."""
    import rasterio
    from rasterio.transform import Affine

    a = np.asarray(array)
    bands = a[None] if a.ndim == 2 else a
    dtype = dtype or (a.dtype.name if a.dtype != np.float64 else "float32")
    kw = dict(driver=driver, width=bands.shape[2], height=bands.shape[1], count=bands.shape[0],
              dtype=dtype, crs=crs, nodata=nodata)
    if transform is not None:
        kw["transform"] = Affine(*transform[:6])
    kw.update(profile)
    import warnings

    from rasterio.errors import NotGeoreferencedWarning

    with rasterio.Env(GDAL_PAM_ENABLED="NO"), warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(path, "w", **kw) as ds:
            ds.write(bands.astype(dtype))
    return path


@pytest.fixture
def make_geotiff():
    """Factory ``make_geotiff(tmp_path, array, *, name="dem.tif", crs=..., transform=..., nodata=None, **profile)``.

    ``transform`` is an affine 6-tuple (default :data:`UTM_TRANSFORM`, 30 m
    cells) or None; ``crs`` an authority string or None; extra keywords go to
    ``rasterio.open`` (``driver="AAIGrid"``, ``dtype="int16"``, ``compress=...``).
    NaN in a float array stays NaN in the file (a nodata without a tag).
    """

    def factory(tmp_path, array, *, name="dem.tif", **kw):
        return write_raster(tmp_path / name, array, **kw)

    return factory


@pytest.fixture
def rng():
    """A fresh, seeded Generator per test (no global state)."""
    return np.random.default_rng(12345)


@pytest.fixture
def cli_runner():
    """A click CliRunner that keeps stderr apart from stdout."""
    from click.testing import CliRunner

    try:
        return CliRunner(mix_stderr=False)
    except TypeError:  # click >= 8.2 always separates them
        return CliRunner()


@pytest.fixture
def jacksboro_path():
    from pathlib import Path

    p = Path(__file__).resolve().parent.parent / "data" / "jacksboro.tif"
    if not p.is_file():
        pytest.skip("data/jacksboro.tif is missing (run `make data`)")
    return p


# -- remote DEMs: a tiled COG and a real HTTP server on loopback -----------------------
@pytest.fixture(scope="session")
def jacksboro_cog(tmp_path_factory):
    """``data/jacksboro.tif`` as a cloud-optimised GeoTIFF: 64 x 64 tiles, overviews 2, 4, 8 (average)."""
    from pathlib import Path

    import rasterio
    from rasterio.shutil import copy as raster_copy

    src = Path(__file__).resolve().parent.parent / "data" / "jacksboro.tif"
    if not src.is_file():
        pytest.skip("data/jacksboro.tif is missing (run `make data`)")
    out = tmp_path_factory.mktemp("cog") / "jacksboro_cog.tif"
    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        raster_copy(src, out, driver="COG", blocksize=64, overview_resampling="average", compress="deflate")
    return out


@pytest.fixture
def loopback(tmp_path, monkeypatch, jacksboro_cog):
    """A :class:`loopback.Loopback` server on 127.0.0.1 serving ``tmp_path/served`` (holding
    ``jacksboro_cog.tif``), its API clipping that COG; GDAL and urllib reach nothing else
    (:func:`loopback.isolated_gdal_env`, with the user cache in ``tmp_path/cache``)."""
    import shutil

    from loopback import Loopback, isolated_gdal_env

    served = tmp_path / "served"
    served.mkdir()
    shutil.copyfile(jacksboro_cog, served / jacksboro_cog.name)
    (tmp_path / "cache").mkdir()
    server = Loopback(served, api_source=jacksboro_cog)
    isolated_gdal_env(monkeypatch, server, tmp_path / "cache")
    yield server
    server.close()
