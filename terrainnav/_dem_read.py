"""Reading a band for :func:`terrainnav.dem.load_dem`: nodata as a mask, and ``size`` from a raster's overviews.

A raster with overviews (a cloud-optimised GeoTIFF has them) is read for
``size=`` from the coarsest overview level that still has at least the
requested number of cells over the region, as GDAL's ``-outsize`` does, so a
64 x 64 grid of a 3600 x 3600 tile reads a few hundred kilobytes instead of
the whole tile.  The overview's cells are then resampled onto the requested
grid with the same rules as the full-resolution path (area-weighted mean of
the valid cells, or the cell under each output centre), with fractional
overlaps, since an overview's cells need not line up with the region's edges.
"""

from __future__ import annotations

import math

import numpy as np

from ._dem_checks import check_elevations, check_read_size
from .errors import InvalidDEMError


def nodata_as_stored(nodata, dtype) -> float:
    """The nodata tag as the band's type stores it (float32 rounding included);
    NaN (matching no cell) when that type cannot hold it.

    >>> nodata_as_stored(-9999, "uint8"), nodata_as_stored(0.1, "float32") == float(np.float32(0.1))
    (nan, True)
    """
    dt = np.dtype(dtype)
    v = float(nodata)
    if np.issubdtype(dt, np.integer):
        info = np.iinfo(dt)
        return v if v.is_integer() and info.min <= v <= info.max else math.nan
    if np.issubdtype(dt, np.floating):
        return float(np.asarray(v).astype(dt))
    return v


def elevations(data, nodata, dtype):
    """``(elevation float64 with NaN on nodata, valid)`` of a masked band read.

    Nodata is the union of the GDAL mask, the nodata value and non-finite values.
    """
    elev = np.ma.getdata(data).astype(np.float64)
    valid = ~np.ma.getmaskarray(data) & np.isfinite(elev)
    if nodata is not None and math.isfinite(nodata):
        valid &= elev != nodata_as_stored(nodata, dtype)
    elev[~valid] = np.nan
    return elev, valid


def square_crop(h, w):
    """``(row0, col0, side)`` of the centred square of an ``h x w`` grid (the offset rounds down)."""
    side = min(h, w)
    return (h - side) // 2, (w - side) // 2, side


def choose_overview(src, ds, band, rows, cols, shape_out, square):
    """The overview level to read ``shape_out`` cells of the region ``rows x cols`` from, or None.

    ``square``: the region is first cropped to its centred square, as
    ``size=N`` does.  Returns a dict with ``level`` (rasterio's
    ``overview_level``), ``shape`` (the overview's rows, cols), ``region``
    (full-resolution ``(r0, r1, c0, c1)`` after the crop) and ``crop`` (the
    crop's offsets inside the window).  None when no overview has enough cells
    or the request would upsample (the full-resolution path then answers).
    """
    import rasterio

    (r0, r1), (c0, c1) = rows, cols
    cr0 = cc0 = 0
    h, w = r1 - r0, c1 - c0
    if square:
        cr0, cc0, side = square_crop(h, w)
        h = w = side
    if shape_out[0] > h or shape_out[1] > w or not ds.overviews(band):
        return None
    best = None
    for level in range(len(ds.overviews(band))):
        with rasterio.open(src, overview_level=level) as ods:
            oh, ow = ods.height, ods.width
        fy, fx = ds.height / oh, ds.width / ow
        if h / fy + 1e-9 >= shape_out[0] and w / fx + 1e-9 >= shape_out[1]:
            if best is None or oh * ow < best["shape"][0] * best["shape"][1]:
                best = {"level": level, "shape": (oh, ow)}
    if best is None:
        return None
    best["region"] = (r0 + cr0, r0 + cr0 + h, c0 + cc0, c0 + cc0 + w)
    best["crop"] = (cr0, cc0)
    return best


def _axis(n_out, lo, length, n_px, resampling):
    """Overview pixels ``j0:j1`` under an axis of ``n_out`` output cells spanning
    ``[lo, lo + length)`` overview pixels, and their ``(n_out, j1 - j0)`` weights
    (overlap lengths; one 1 per row for ``nearest``)."""
    j0 = max(0, math.floor(lo + 1e-9))
    j1 = min(n_px, math.ceil(lo + length - 1e-9))
    j1 = max(j1, j0 + 1)
    if resampling == "nearest":
        centre = lo + length * (np.arange(n_out) + 0.5) / n_out
        idx = np.clip(np.floor(centre).astype(np.int64), j0, j1 - 1) - j0
        wts = np.zeros((n_out, j1 - j0))
        wts[np.arange(n_out), idx] = 1.0
        return j0, j1, wts
    edges = lo + length * np.arange(n_out + 1, dtype=np.float64) / n_out
    j = np.arange(j0, j1, dtype=np.float64)[None, :]
    wts = np.minimum(edges[1:, None], j + 1) - np.maximum(edges[:-1, None], j)
    return j0, j1, np.clip(wts, 0.0, None)


def read_overview(src, ds, band, choice, shape_out, resampling, where):
    """``(elevation, valid)`` on the ``shape_out`` grid of ``choice['region']``, read from its overview."""
    import rasterio
    from rasterio.windows import Window

    oh, ow = choice["shape"]
    fy, fx = ds.height / oh, ds.width / ow
    r0, r1, c0, c1 = choice["region"]
    i0, i1, wr = _axis(shape_out[0], r0 / fy, (r1 - r0) / fy, oh, resampling)
    j0, j1, wc = _axis(shape_out[1], c0 / fx, (c1 - c0) / fx, ow, resampling)
    dtype = ds.dtypes[band - 1]
    check_read_size(i1 - i0, j1 - j0, dtype, where)
    with rasterio.open(src, overview_level=choice["level"]) as ods:
        try:
            data = ods.read(band, window=Window.from_slices((i0, i1), (j0, j1)), masked=True)
        except Exception as err:  # noqa: BLE001 - GDAL's read errors, as load_dem words them
            msg = " ".join(str(err).split())[:160]
            raise InvalidDEMError(f"{where}: cannot read band {band} at overview level {choice['level']}: "
                                  f"the file is damaged or truncated ({msg})") from err
    elev, valid = elevations(data, ds.nodatavals[band - 1], dtype)
    check_elevations(elev, valid, where)
    choice["window"] = [[i0, i1], [j0, j1]]
    if resampling == "nearest":
        pick_r, pick_c = wr.argmax(axis=1), wc.argmax(axis=1)
        ok = valid[np.ix_(pick_r, pick_c)]
        return np.where(ok, elev[np.ix_(pick_r, pick_c)], np.nan), ok
    num = wr @ np.where(valid, elev, 0.0) @ wc.T
    den = wr @ valid.astype(np.float64) @ wc.T
    ok = den > 1e-12
    out = np.full(shape_out, np.nan)
    out[ok] = num[ok] / den[ok]
    return out, ok
