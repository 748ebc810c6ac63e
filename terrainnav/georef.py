"""Coordinate helpers: map CRS ``(x, y)`` <-> ``(lon, lat)``, metres per degree; GeoTIFFs on a terrain's grid.

rasterio is imported lazily, only when a real reprojection is needed or a
raster is written (:func:`write_geotiff`);
``EPSG:4326`` (and ``OGC:CRS84``) pass straight through, so lon/lat maps
work without touching GDAL.  Order conventions (``docs/conventions.md``):
world order is ``(x, y)``, geographic order is ``(lon, lat)``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import tempfile
import threading
from functools import lru_cache

import numpy as np

from .errors import InvalidParameterError

#: WGS 84 ellipsoid.
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)

_LONLAT_NAMES = {"EPSG:4326", "OGC:CRS84", "CRS84", "WGS84"}


def metres_per_degree(lat):
    """Metres per degree of latitude and of longitude at latitude ``lat`` (WGS 84).

    Uses the ellipsoid's meridional radius ``M`` and prime-vertical radius ``N``:
    ``m_lat = M * pi/180``, ``m_lon = N * cos(lat) * pi/180``.

    >>> m_lat, m_lon = metres_per_degree(0.0)
    >>> round(float(m_lat)), round(float(m_lon))
    (110574, 111319)
    """
    phi = np.radians(np.asarray(lat, dtype=np.float64))
    s2 = np.sin(phi) ** 2
    w = np.sqrt(1.0 - _E2 * s2)
    m = WGS84_A * (1.0 - _E2) / w ** 3
    n = WGS84_A / w
    k = math.pi / 180.0
    return m * k, n * np.cos(phi) * k


def _norm(crs) -> str | None:
    if crs is None:
        return None
    return str(crs).strip()


def is_lonlat(crs) -> bool:
    """True when ``crs`` is plain WGS 84 lon/lat (no reprojection needed)."""
    c = _norm(crs)
    return c is not None and c.upper() in _LONLAT_NAMES


@contextlib.contextmanager
def quiet_gdal():
    """Run GDAL/PROJ calls with their own error chatter kept off stderr and the log.

    Inside, GDAL reports through rasterio's error handler (exceptions the
    caller turns into one clear error) instead of printing ``ERROR 1: ...``,
    and what the C libraries still print straight to file descriptor 2 (libtiff
    does, for some damaged files) goes to the ``terrainnav`` log at DEBUG level.
    """
    import rasterio

    log = logging.getLogger("rasterio")
    old = log.level
    log.setLevel(logging.CRITICAL)
    try:
        with _c_stderr_to_log(), rasterio.Env():
            yield
    finally:
        log.setLevel(old)


_redirect_lock = threading.RLock()
_redirect_depth = [0]


@contextlib.contextmanager
def _c_stderr_to_log():
    """Point file descriptor 2 at a temporary file for the block; log what lands there."""
    with _redirect_lock:
        _redirect_depth[0] += 1
        try:
            if _redirect_depth[0] > 1:
                yield
                return
            try:
                saved = os.dup(2)
            except OSError:
                yield
                return
            with tempfile.TemporaryFile() as tmp:
                with contextlib.suppress(Exception):
                    sys.stderr.flush()
                os.dup2(tmp.fileno(), 2)
                try:
                    yield
                finally:
                    os.dup2(saved, 2)
                    os.close(saved)
                    tmp.seek(0)
                    text = tmp.read(4096).decode("utf-8", "replace").strip()
                    if text:
                        logging.getLogger("terrainnav").debug("GDAL wrote: %s", " ".join(text.split())[:300])
        finally:
            _redirect_depth[0] -= 1


@lru_cache(maxsize=32)
def _crs_info(crs: str):
    from rasterio.crs import CRS  # lazy: only when a CRS must be interpreted

    try:
        with quiet_gdal():
            obj = CRS.from_user_input(crs)
    except Exception as err:  # noqa: BLE001 - CRSError, and GDAL's other refusals of odd strings
        msg = " ".join(str(err).split())[:120]
        raise InvalidParameterError(f"not a CRS that GDAL understands: {crs[:80]!r} ({msg})") from err
    factor = 1.0
    if obj.is_projected:
        try:
            factor = float(obj.linear_units_factor[1])
        except Exception:  # noqa: BLE001 - GDAL has no unit for some CRS; assume metres
            factor = 1.0
    return obj.is_geographic, factor


def is_geographic(crs) -> bool:
    """True when ``crs`` is a geographic (degrees) CRS; False for projected or None."""
    c = _norm(crs)
    if c is None:
        return False
    if is_lonlat(c):
        return True
    return _crs_info(c)[0]


def linear_unit_metres(crs) -> float:
    """Metres per map unit of a projected CRS (1.0 for metres, 0.3048 for feet).

    ``None`` (no CRS) is assumed to be metres.
    """
    c = _norm(crs)
    if c is None or is_lonlat(c):
        return 1.0
    return _crs_info(c)[1]


def _check_crs(crs):
    c = _norm(crs)
    if c is None:
        raise InvalidParameterError("the map has no CRS, so lon/lat cannot be converted; use row,col or map x,y")
    return c


def _warp(src, dst, xs, ys):
    """Points ``(xs, ys)`` reprojected from ``src`` to ``dst`` by GDAL; InvalidParameterError if it cannot."""
    from rasterio.warp import transform

    try:
        with quiet_gdal():
            return transform(src, dst, xs.ravel().tolist(), ys.ravel().tolist())
    except Exception as err:  # noqa: BLE001 - CRSError and GDAL's other refusals
        msg = " ".join(str(err).split())[:120]
        raise InvalidParameterError(f"cannot reproject from {src[:80]!r} to {dst[:80]!r} ({msg})") from err


def to_lonlat(crs, xs, ys):
    """``(lon, lat)`` arrays of map points ``(xs, ys)`` given in ``crs``.

    >>> to_lonlat("EPSG:4326", [10.5], [45.0])
    (array([10.5]), array([45.]))
    """
    c = _check_crs(crs)
    xs = np.atleast_1d(np.asarray(xs, dtype=np.float64))
    ys = np.atleast_1d(np.asarray(ys, dtype=np.float64))
    if xs.shape != ys.shape:
        raise InvalidParameterError(f"xs and ys must have one shape, got {xs.shape} and {ys.shape}")
    if is_lonlat(c):
        return xs.copy(), ys.copy()
    lon, lat = _warp(c, "EPSG:4326", xs, ys)
    return np.asarray(lon).reshape(xs.shape), np.asarray(lat).reshape(xs.shape)


def from_lonlat(crs, lons, lats):
    """Map coordinates ``(x, y)`` in ``crs`` of points given as ``(lon, lat)``.

    >>> from_lonlat("EPSG:4326", [10.5], [45.0])
    (array([10.5]), array([45.]))
    """
    c = _check_crs(crs)
    lons = np.atleast_1d(np.asarray(lons, dtype=np.float64))
    lats = np.atleast_1d(np.asarray(lats, dtype=np.float64))
    if lons.shape != lats.shape:
        raise InvalidParameterError(f"lons and lats must have one shape, got {lons.shape} and {lats.shape}")
    bad = ~((np.abs(lats) <= 90) & np.isfinite(lons))
    if bad.any():
        i = int(np.flatnonzero(bad.ravel())[0])
        raise InvalidParameterError(f"not a lon,lat point: ({lons.ravel()[i]:g}, {lats.ravel()[i]:g}); "
                                    f"latitude must be in [-90, 90]")
    if is_lonlat(c):
        return lons.copy(), lats.copy()
    x, y = _warp("EPSG:4326", c, lons, lats)
    return np.asarray(x).reshape(lons.shape), np.asarray(y).reshape(lons.shape)


def reproject(src, dst, xs, ys):
    """Points ``(xs, ys)`` given in CRS ``src`` as ``(x, y)`` arrays in CRS ``dst``.

    Either CRS is any string GDAL reads (``"EPSG:32617"``, an OGC URN, WKT);
    geographic ones take longitude as x.  InvalidParameterError when GDAL cannot.

    >>> reproject("urn:ogc:def:crs:OGC:1.3:CRS84", "EPSG:4326", [10.5], [45.0])
    (array([10.5]), array([45.]))
    """
    src, dst = _check_crs(src), _check_crs(dst)
    xs = np.atleast_1d(np.asarray(xs, dtype=np.float64))
    ys = np.atleast_1d(np.asarray(ys, dtype=np.float64))
    if xs.shape != ys.shape:
        raise InvalidParameterError(f"xs and ys must have one shape, got {xs.shape} and {ys.shape}")
    x, y = _warp(src, dst, xs, ys)
    return np.asarray(x, dtype=np.float64).reshape(xs.shape), np.asarray(y, dtype=np.float64).reshape(xs.shape)


def cell_lonlat(terrain, rows, cols):
    """``(lon, lat)`` of the centres of cells ``(rows, cols)`` of a georeferenced terrain."""
    x, y = terrain.xy(rows, cols)
    return to_lonlat(terrain.crs, x, y)


def lonlat_bounds(terrain):
    """``(west, south, east, north)`` of a georeferenced terrain, in degrees.

    Taken over the grid's outline (corners and edge midpoints), so it is exact
    for lon/lat grids and close for projected ones.
    """
    h, w = terrain.shape
    a, b, c, d, e, f = terrain.transform
    t = np.linspace(0.0, 1.0, 9)
    cols = np.concatenate([t * w, t * w, np.zeros(9), np.full(9, float(w))])
    rows = np.concatenate([np.zeros(9), np.full(9, float(h)), t * h, t * h])
    x = a * cols + b * rows + c
    y = d * cols + e * rows + f
    lon, lat = to_lonlat(terrain.crs, x, y)
    return float(lon.min()), float(lat.min()), float(lon.max()), float(lat.max())


def write_geotiff(path, data, transform, crs=None, *, nodata=None, description=None):
    """Write a 2-D array as a one-band, deflate-compressed GeoTIFF at ``path``.

    ``transform`` is the affine ``(a, b, c, d, e, f)`` of the grid's cell
    corners, ``crs`` an authority string or WKT (None: no CRS), ``nodata``
    the band's nodata tag, ``description`` the band's name.
    """
    import rasterio
    from rasterio.transform import Affine

    a = np.asarray(data)
    h, w = a.shape
    with quiet_gdal(), rasterio.open(path, "w", driver="GTiff", width=w, height=h, count=1, dtype=a.dtype.name,
                                     crs=crs, transform=Affine(*transform[:6]), nodata=nodata,
                                     compress="deflate") as ds:
        ds.write(a, 1)
        if description:
            ds.set_band_description(1, description)


def mask_polygons(mask, transform):
    """Polygons (GeoJSON-style lists of rings, map coordinates) outlining the True cells of ``mask``.

    Each 8-connected group of cells becomes one polygon, its outer ring
    first, then its holes; rings are closed and follow cell edges
    (``rasterio.features.shapes``).
    """
    from rasterio.features import shapes
    from rasterio.transform import Affine

    m = np.ascontiguousarray(mask, dtype=np.uint8)
    with quiet_gdal():
        return [geom["coordinates"] for geom, value in shapes(m, mask=m.astype(bool), connectivity=8,
                                                              transform=Affine(*transform[:6])) if value]
