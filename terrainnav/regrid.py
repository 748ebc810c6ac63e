"""Square metric cells before gridding: reprojection, a bounding-box window, a cell size for a bare grid.

:func:`load_dem_metric` is :func:`terrainnav.dem.load_dem` with three more
choices a field team makes before a graph is built:

- ``crs="utm"`` (the UTM zone of the DEM's centre) or ``"EPSG:N"``: the DEM is
  reprojected with ``rasterio.warp.reproject`` onto square cells (the
  geometric mean of GDAL's suggested resolution, or ``cell_size`` metres)
  before any ``size`` resampling; nodata stays nodata (source nodata is
  excluded from every output cell's kernel, cells with no source data are
  nodata);
- ``bbox=(west, south, east, north)`` in lon/lat (``bbox_crs="EPSG:4326"``,
  the default), in the DEM's own units (``bbox_crs="map"``) or in any CRS:
  only the cells of that window are read;
- ``cell_size=M`` for a DEM without a CRS: its cells are ``M`` metres square
  (before ``size``).  A DEM without a CRS and without ``cell_size`` is refused,
  since its cell size in metres is unknown.

:func:`crop_note` says in one line what ``size=N`` cropped.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from . import georef, remote
from .dem import load_dem
from ._validation import short_repr
from .errors import InvalidDEMError, InvalidParameterError

#: How a bbox's CRS may be named besides a CRS string.
BBOX_CRS_WORDS = {"lonlat": "EPSG:4326", "wgs84": "EPSG:4326"}


def utm_zone(lon: float, lat: float) -> str:
    """The WGS 84 UTM CRS of the zone holding ``(lon, lat)``: ``"EPSG:326zz"`` north, ``"EPSG:327zz"`` south.

    >>> utm_zone(-84.25, 36.59), utm_zone(151.2, -33.9), utm_zone(180.0, 0.0)
    ('EPSG:32616', 'EPSG:32756', 'EPSG:32660')
    """
    zone = min(int(math.floor((lon + 180.0) / 6.0)) + 1, 60)
    return f"EPSG:{(32600 if lat >= 0 else 32700) + zone}"


def check_bbox(bbox, where="--bbox"):
    """``(west, south, east, north)`` as floats, west < east and south < north."""
    try:
        vals = tuple(float(v) for v in bbox)
    except (TypeError, ValueError):
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise InvalidParameterError(f"{where} must be four numbers W,S,E,N, got {short_repr(bbox)}")
    w, s, e, n = vals
    if not (w < e and s < n):
        raise InvalidParameterError(f"{where} {w:g},{s:g},{e:g},{n:g}: west must be below east and south below north")
    return vals


def crop_note(terrain) -> str | None:
    """One line on what ``size=N`` cropped to make the raster square, or None when it cropped nothing.

    >>> from terrainnav.terrain import Terrain
    >>> t = Terrain.from_array(np.ones((4, 4)))
    >>> t = dataclasses.replace(t, meta={"crop": [[0, 344], [29, 373]], "source_shape": [344, 403], "window": None})
    >>> crop_note(t)
    '--size keeps the centred 344x344 square of the 344x403 raster: columns 29:373 (29 dropped in the west, 30 in the east, 14.6% of the width)'
    """
    meta = terrain.meta or {}
    crop = meta.get("crop")
    if not crop:
        return None
    (r0, r1), (c0, c1) = crop
    win = meta.get("window")
    h = (win[0][1] - win[0][0]) if win else meta["source_shape"][0]
    w = (win[1][1] - win[1][0]) if win else meta["source_shape"][1]
    if (r1 - r0, c1 - c0) == (h, w):
        return None
    if c1 - c0 < w:
        what, lo, hi, side, total = "columns", c0, c1, ("west", "east"), w
    else:
        what, lo, hi, side, total = "rows", r0, r1, ("north", "south"), h
    dropped = total - (hi - lo)
    return (f"--size keeps the centred {r1 - r0}x{c1 - c0} square of the {h}x{w} raster: {what} {lo}:{hi} "
            f"({lo} dropped in the {side[0]}, {total - hi} in the {side[1]}, {100 * dropped / total:.1f}% of the "
            f"{'width' if what == 'columns' else 'height'})")


def load_dem_metric(path, *, crs=None, bbox=None, bbox_crs="EPSG:4326", cell_size=None, band=1, size=None,
                    resampling="average", height_range=(0, 10), require_crs=False):
    """Read a DEM as :func:`terrainnav.dem.load_dem` does, after reprojection / windowing (module docstring).

    Parameters
    ----------
    crs : {"utm"} or str, optional
        Reproject onto square cells in this CRS first.
    bbox : (west, south, east, north), optional
        Read only this window (in ``bbox_crs``: ``"EPSG:4326"``, ``"lonlat"``,
        ``"map"`` for the DEM's own CRS, or any CRS string).
    cell_size : float, optional
        Metres per cell: of a DEM without a CRS, or of the reprojected grid.
    require_crs : bool
        Refuse a DEM without a CRS unless ``cell_size`` is given.

    Raises
    ------
    InvalidDEMError
        One line naming the file: no CRS (with ``require_crs``), a ``bbox``
        outside the DEM, a CRS GDAL cannot use, and whatever ``load_dem`` refuses.
    """
    where = str(path)
    if bbox is not None:
        bbox = check_bbox(bbox)
    if cell_size is not None and not (isinstance(cell_size, (int, float)) and math.isfinite(cell_size)
                                      and cell_size > 0):
        raise InvalidParameterError(f"--cell-size must be a positive number of metres, got {cell_size!r}")
    src = _source_info(path, band, where)
    if src["crs"] is None:
        if crs is not None:
            raise InvalidDEMError(f"{where}: the DEM has no CRS, so it cannot be reprojected to {crs}; "
                                  f"give --cell-size M instead")
        if require_crs and cell_size is None:
            raise InvalidDEMError(f"{where}: the DEM has no CRS, so its cell size in metres is unknown; "
                                  f"give --cell-size M (metres per cell)")
    window = None
    if bbox is not None:
        window = _bbox_window(src, bbox, bbox_crs, where)
    if crs is None:
        t = load_dem(path, band=band, size=size, window=window, resampling=resampling, height_range=height_range)
        if src["crs"] is None and cell_size is not None:
            t = _with_cell_size(t, cell_size, src["shape"])
        return t
    try:
        return _warped(path, where, src, crs, window, cell_size, band, size, resampling, height_range)
    except (InvalidDEMError, InvalidParameterError):
        raise
    except Exception as err:  # noqa: BLE001 - GDAL's refusals (an unknown CRS, a failed warp) in one line
        raise InvalidDEMError(f"{where}: cannot reproject to {crs} ({type(err).__name__}: "
                              f"{' '.join(str(err).split())[:160]})") from err


def _source_info(path, band, where):
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    try:
        with remote.remote_env(path), georef.quiet_gdal(), warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(remote.gdal_path(path)) as ds:
                crs = None if ds.crs is None else (f"EPSG:{ds.crs.to_epsg()}" if ds.crs.to_epsg() else ds.crs.to_wkt())
                return {"crs": crs, "transform": tuple(ds.transform)[:6], "shape": (ds.height, ds.width)}
    except Exception:  # noqa: BLE001 - load_dem gives the one-line reason for anything unreadable
        load_dem(path, band=band)
        raise


def _bbox_window(src, bbox, bbox_crs, where):
    """Whole-cell ``((r0, r1), (c0, c1))`` covering ``bbox`` inside the raster."""
    from rasterio.warp import transform_bounds

    name = BBOX_CRS_WORDS.get(str(bbox_crs).lower(), bbox_crs)
    if str(name).lower() == "map":
        if src["crs"] is None:
            name = None
        else:
            name = src["crs"]
    w, s, e, n = bbox
    if name is not None and src["crs"] is None:
        raise InvalidDEMError(f"{where}: the DEM has no CRS, so a --bbox in {name} cannot be placed on it; "
                              f"give it in map units with --bbox-crs map")
    if name is not None and georef.is_geographic(name) and not (-90 <= s and n <= 90):
        raise InvalidParameterError(f"--bbox {w:g},{s:g},{e:g},{n:g}: latitudes must be within -90..90")
    if name is not None and name != src["crs"]:
        try:
            with georef.quiet_gdal():
                w, s, e, n = transform_bounds(name, src["crs"], w, s, e, n, densify_pts=21)
        except Exception as err:  # noqa: BLE001 - CRSError and GDAL's other refusals
            raise InvalidParameterError(f"--bbox-crs {bbox_crs!r}: cannot place the box on the DEM "
                                        f"({' '.join(str(err).split())[:120]})") from err
    a, b, c, d, ee, f = src["transform"]
    h, wd = src["shape"]
    if b or d:
        raise InvalidDEMError(f"{where}: --bbox needs a north-up raster (its transform is rotated)")
    cols = sorted(((w - c) / a, (e - c) / a))
    rows = sorted(((n - f) / ee, (s - f) / ee))
    c0, c1 = max(0, math.floor(cols[0] + 1e-9)), min(wd, math.ceil(cols[1] - 1e-9))
    r0, r1 = max(0, math.floor(rows[0] + 1e-9)), min(h, math.ceil(rows[1] - 1e-9))
    if c1 - c0 < 1 or r1 - r0 < 1 or (c1 - c0) * (r1 - r0) < 2:
        left, top = c, f
        right, bottom = c + a * wd, f + ee * h
        raise InvalidDEMError(f"{where}: --bbox {bbox[0]:g},{bbox[1]:g},{bbox[2]:g},{bbox[3]:g} holds no two cells of "
                              f"the DEM (it covers x {min(left, right):g}..{max(left, right):g}, "
                              f"y {min(top, bottom):g}..{max(top, bottom):g} in {src['crs'] or 'map units'})")
    return (r0, r1), (c0, c1)


def _with_cell_size(t, metres, src_shape):
    """``t`` with cells of ``metres`` per source cell, scaled by its resampling."""
    meta = t.meta or {}
    win = meta.get("window")
    crop = meta.get("crop")
    h, w = (src_shape if not win else (win[0][1] - win[0][0], win[1][1] - win[1][0]))
    if crop:
        h, w = crop[0][1] - crop[0][0], crop[1][1] - crop[1][0]
    cell = (metres * h / t.shape[0], metres * w / t.shape[1])
    return dataclasses.replace(t, cell_size=cell, source=f"{t.source}, cells {metres:g} m (--cell-size)",
                               meta={**meta, "cell_size_given_m": float(metres)})


def _warped(path, where, src, crs, window, cell_size, band, size, resampling, height_range):
    """Reproject (the window of) the DEM into ``crs`` in memory, then load it with load_dem."""
    import rasterio
    from rasterio.io import MemoryFile
    from rasterio.warp import Resampling, calculate_default_transform, reproject

    raw = load_dem(path, band=band, window=window, height_range=None)  # load_dem's nodata rules and checks
    a, b, c, d, e, f = raw.transform
    h, w = raw.shape
    left, top = c, f
    right, bottom = c + a * w + b * h, f + d * w + e * h
    if str(crs).lower() == "utm":
        lon, lat = georef.to_lonlat(src["crs"], [(left + right) / 2], [(top + bottom) / 2])
        dst = utm_zone(float(lon[0]), float(lat[0]))
    else:
        dst = str(crs)
        try:
            if georef.is_geographic(dst):
                raise InvalidParameterError(f"--crs {dst}: a geographic CRS has no square metric cells; "
                                            f"use utm or a projected EPSG code")
        except ValueError as err:
            if isinstance(err, InvalidParameterError):
                raise
            raise InvalidParameterError(f"--crs {dst!r}: {err}") from err
    res = None if cell_size is None else (float(cell_size), float(cell_size))
    with georef.quiet_gdal(), warnings.catch_warnings():
        warnings.simplefilter("ignore", PendingDeprecationWarning)  # affine's notice from inside rasterio.warp
        tr, dw, dh = calculate_default_transform(src["crs"], dst, w, h, left=min(left, right), bottom=min(top, bottom),
                                                 right=max(left, right), top=max(top, bottom), resolution=res)
        if res is None:  # square cells of the suggested area
            side = math.sqrt(abs(tr.a * tr.e))
            x0, y0 = tr.c, tr.f
            x1, y1 = x0 + tr.a * dw, y0 + tr.e * dh
            dw, dh = max(1, round((x1 - x0) / side)), max(1, round((y0 - y1) / side))
            tr = rasterio.transform.Affine(side, 0, x0, 0, -side, y0)
        out = np.full((dh, dw), np.nan, dtype=np.float64)
        source = np.where(raw.valid, raw.elevation, np.nan)
        method = Resampling.average if resampling == "average" else Resampling.nearest
        reproject(source, out, src_transform=rasterio.transform.Affine(*raw.transform), src_crs=src["crs"],
                  src_nodata=np.nan, dst_transform=tr, dst_crs=dst, dst_nodata=np.nan, resampling=method)
        with MemoryFile() as mem:
            with mem.open(driver="GTiff", width=dw, height=dh, count=1, dtype="float64", crs=dst, transform=tr,
                          nodata=np.nan) as ds:
                ds.write(out, 1)
            t = load_dem(mem.name, size=size, resampling=resampling, height_range=height_range)
    steps = f"reprojected {src['crs']} -> {dst} onto {dh}x{dw} square cells of {abs(tr.a):.2f} m"
    source_text = t.source.replace(mem.name, f"{raw.source}, {steps}", 1)
    meta = {**t.meta, "path": where, "band": int(band), "window": None, "read_window": raw.meta.get("window"),
            "reprojected": {"from": src["crs"], "to": dst, "cell_m": abs(tr.a), "shape": [dh, dw]}}
    return dataclasses.replace(t, source=source_text, meta=meta)
