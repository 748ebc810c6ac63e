"""Read a DEM with rasterio into a :class:`~terrainnav.terrain.Terrain`.

Anything GDAL reads works: GeoTIFF/COG, Arc/Info ASCII grid (``.asc``), SRTM
``.hgt``, ...  See ``docs/dem.md`` for nodata handling, resampling, cell size
in geographic CRSs and the cost variants built on top.

This module (with :mod:`terrainnav.georef`) is the only one that imports
rasterio, and it does so inside :func:`load_dem`, so ``import terrainnav``
stays light.
"""

from __future__ import annotations

import math
import stat
import warnings
from pathlib import Path

import numpy as np

from . import georef, remote
from ._dem_read import choose_overview, elevations, read_overview, square_crop
from ._dem_checks import (_check_height_range, _check_size, _is_int, _window_bounds, check_ascii_grid,
                          check_band_dtype, check_elevations, check_read_size)
from ._fields import check_transform
from .errors import BudgetExceeded, InvalidDEMError, InvalidParameterError
from .terrain import Terrain, normalise_heights

#: Resampling methods of :func:`load_dem`.
RESAMPLING = ("average", "nearest")

#: Relative change of the east-west cell size across a geographic grid above
#: which :func:`load_dem` warns (its single cell size is then an approximation).
#: 2% lets a 1-degree SRTM tile below ~50 degrees of latitude pass quietly.
CELL_SIZE_TOLERANCE = 0.02


class GeographicCellSizeWarning(UserWarning):
    """A lon/lat grid spans so many latitudes that one cell size does not fit it."""


# -- resampling kernels (plain numpy) -----------------------------------------
def _overlap_weights(n_out: int, n_in: int) -> np.ndarray:
    """``(n_out, n_in)`` overlap of output cell ``i`` with input cell ``j``.

    In integer units of ``1 / (n_out * n_in)`` of the axis, so exact: output
    cell ``i`` spans ``[i*n_in, (i+1)*n_in)`` and input cell ``j`` spans
    ``[j*n_out, (j+1)*n_out)``.
    """
    i = np.arange(n_out, dtype=np.int64)[:, None]
    j = np.arange(n_in, dtype=np.int64)[None, :]
    lo = np.maximum(i * n_in, j * n_out)
    hi = np.minimum((i + 1) * n_in, (j + 1) * n_out)
    return np.maximum(hi - lo, 0).astype(np.float64)


def resample_average(elev: np.ndarray, valid: np.ndarray, shape) -> tuple:
    """Area-weighted mean of the *valid* input cells under each output cell.

    An output cell is valid when at least one valid input cell overlaps it
    (GDAL's "average" rule); invalid inputs carry weight 0, so nodata never
    enters a mean.

    >>> z = np.array([[1., 3., np.nan, np.nan], [5., 7., np.nan, 9.]])
    >>> resample_average(z, np.isfinite(z), (1, 2))
    (array([[4., 9.]]), array([[ True,  True]]))
    """
    wr = _overlap_weights(shape[0], elev.shape[0])
    wc = _overlap_weights(shape[1], elev.shape[1])
    v = valid.astype(np.float64)
    num = wr @ np.where(valid, elev, 0.0) @ wc.T
    den = wr @ v @ wc.T
    ok = den > 0
    out = np.full(shape, np.nan)
    out[ok] = num[ok] / den[ok]
    return out, ok


def resample_nearest(elev: np.ndarray, valid: np.ndarray, shape) -> tuple:
    """The input cell under each output cell's centre (nodata stays nodata).

    >>> z = np.arange(16.).reshape(4, 4)
    >>> resample_nearest(z, z >= 0, (2, 2))[0]
    array([[ 5.,  7.],
           [13., 15.]])
    """
    rows = ((2 * np.arange(shape[0]) + 1) * elev.shape[0]) // (2 * shape[0])
    cols = ((2 * np.arange(shape[1]) + 1) * elev.shape[1]) // (2 * shape[1])
    ok = valid[np.ix_(rows, cols)]
    out = np.where(ok, elev[np.ix_(rows, cols)], np.nan)
    return out, ok


# -- georeferencing -----------------------------------------------------------
def _sub_transform(t, r0, c0, sy, sx):
    """Transform of a grid whose cell (0, 0) corner is old ``(r0, c0)`` and whose
    cells are ``sy`` old rows by ``sx`` old columns."""
    a, b, c, d, e, f = t
    return (a * sx, b * sy, a * c0 + b * r0 + c, d * sx, e * sy, d * c0 + e * r0 + f)


def cell_size_metres(transform, shape, crs, *, where="DEM"):
    """``(row_size, col_size)`` in metres of a grid with ``transform`` in ``crs``.

    Projected CRSs: the transform's step lengths times the CRS's linear unit.
    Geographic CRSs: degrees converted to metres on the WGS 84 ellipsoid at the
    latitude of the grid's centre; warns (:class:`GeographicCellSizeWarning`)
    when the east-west size changes by more than ``CELL_SIZE_TOLERANCE`` between
    the grid's northern and southern edges.

    >>> cell_size_metres((1/1200, 0, -84.4, 0, -1/1200, 36.7), (344, 403), "EPSG:4326")  # doctest: +ELLIPSIS
    (92.4..., 74.6...)
    """
    a, b, c, d, e, f = transform
    h, w = shape
    if not georef.is_geographic(crs):
        k = georef.linear_unit_metres(crs)
        return math.hypot(b, e) * k, math.hypot(a, d) * k
    lat_c = d * w / 2 + e * h / 2 + f
    m_lat, m_lon = (float(v) for v in georef.metres_per_degree(lat_c))
    lats = [f, d * w + f, e * h + f, d * w + e * h + f]
    lons_m = georef.metres_per_degree(np.array(lats))[1]
    spread = float(lons_m.max() - lons_m.min()) / m_lon
    if spread > CELL_SIZE_TOLERANCE:
        warnings.warn(
            f"{where}: the grid spans latitudes {min(lats):.3f}..{max(lats):.3f}; its east-west cell size "
            f"varies by {100 * spread:.1f}% and is taken at the centre ({lat_c:.3f}), so distances and "
            f"slopes far from the centre are off by up to that much (reproject to a metric CRS to avoid it)",
            GeographicCellSizeWarning, stacklevel=3)
    return math.hypot(b * m_lon, e * m_lat), math.hypot(a * m_lon, d * m_lat)


def _crs_string(crs) -> str | None:
    if crs is None:
        return None
    epsg = crs.to_epsg()
    return f"EPSG:{epsg}" if epsg else crs.to_wkt()


# -- public -------------------------------------------------------------------
def load_dem(path, *, band=1, size=None, window=None, resampling="average", height_range=(0, 10),
             overviews=True) -> Terrain:
    """Read band ``band`` of the raster at ``path`` as a :class:`Terrain`.

    Parameters
    ----------
    path : str or path-like
        Any raster GDAL reads (GeoTIFF/COG, ``.asc``, ``.hgt``, ...), or a URL
        (``https://``, ``s3://``, ``gs://``, or a GDAL ``/vsi...`` path) read
        by byte ranges (:mod:`terrainnav.remote`).
    band : int, default 1
        1-based band number.
    size : int or (int, int), optional
        ``N`` gives an ``N x N`` grid (the paper's 64 x 64): a non-square raster
        (or window) is first cropped to its centred square (side = the shorter
        side), then resampled.  ``(rows, cols)`` resamples the whole raster to
        that shape (the aspect may change).  ``None`` keeps full resolution.
        Each side must be between 2 (1 for one side of a pair) and the
        raster's side: terrainnav never upsamples.
    window : rasterio.windows.Window or ((row0, row1), (col0, col1)), optional
        Read only this part of the raster (applied before ``size``).
    resampling : {"average", "nearest"}, default "average"
        ``"average"``: area-weighted mean of the valid cells under each output
        cell; an output cell is nodata only when all of them are.
        ``"nearest"``: the cell under each output cell's centre.
    height_range : (float, float) or None, default (0, 10)
        Normalise valid heights linearly onto this range (the paper's [0, 10]);
        ``None`` keeps metres.
    overviews : bool, default True
        With ``size``, read from the coarsest overview level of the band that
        still has at least ``size`` cells over the (cropped) window, as GDAL's
        ``-outsize`` does (:mod:`terrainnav._dem_read`); False reads full
        resolution.  A raster without overviews is read at full resolution
        either way.

    Returns
    -------
    Terrain
        ``elevation`` in the file's units (metres for every usual DEM),
        ``heights`` normalised, ``valid`` False on nodata; ``cell_size`` in
        metres (geographic CRSs: at the grid's centre latitude, see
        :func:`cell_size_metres`); ``source`` and ``meta`` record the file and
        the processing.

    Raises
    ------
    InvalidDEMError
        Missing or unreadable file, damaged data, a band that does not exist,
        no valid cell, a single cell, a bad ``size``/``window``, a flat DEM.

    Notes
    -----
    Nodata is the union of the band's GDAL mask (nodata tag, internal mask,
    alpha), an explicit nodata value, and non-finite values (some tiles carry
    NaN with no tag).

    Examples
    --------
    >>> import numpy as np, rasterio, tempfile, os
    >>> from rasterio.transform import Affine
    >>> f = os.path.join(tempfile.mkdtemp(), "tiny.tif")
    >>> z = np.arange(20, dtype="float32").reshape(4, 5)
    >>> z[0, 0] = -9999
    >>> with rasterio.open(f, "w", driver="GTiff", width=5, height=4, count=1, dtype="float32",
    ...                    crs="EPSG:32617", transform=Affine(30, 0, 500000, 0, -30, 4000000),
    ...                    nodata=-9999) as ds:
    ...     ds.write(z, 1)
    >>> t = load_dem(f, height_range=None)
    >>> t.shape, t.cell_size, int(t.valid.sum()), t.crs
    ((4, 5), (30.0, 30.0), 19, 'EPSG:32617')
    >>> t2 = load_dem(f, size=2, height_range=None)  # centred 4x4 crop, 2x2 means of valid cells
    >>> t2.elevation, t2.cell_size
    (array([[ 4.,  5.],
           [13., 15.]]), (60.0, 60.0))
    >>> import shutil; shutil.rmtree(os.path.dirname(f))
    """
    where = str(path)
    try:
        with remote.remote_env(path):
            return _load_dem(path, where, band, size, window, resampling, height_range, overviews)
    except (InvalidDEMError, BudgetExceeded):
        raise
    except MemoryError as err:
        raise InvalidDEMError(f"{where}: not enough memory to read the raster") from err
    except Exception as err:  # noqa: BLE001 - a hostile raster must never surface as a traceback
        raise InvalidDEMError(f"{where}: cannot use the raster ({type(err).__name__}: {_one_line(err)[:160]})") \
            from err


def _load_dem(path, where, band, size, window, resampling, height_range, overviews) -> Terrain:
    shape_out, square = _check_size(size, where)
    if resampling not in RESAMPLING:
        raise InvalidDEMError(f"{where}: unknown resampling {resampling!r}; choose one of {RESAMPLING}")
    hr = _check_height_range(height_range, where)
    if not _is_int(band) or band < 1:
        raise InvalidDEMError(f"{where}: band must be an integer >= 1 (bands count from 1), got {band!r}")
    virtual = remote.is_virtual(path)
    p = remote.gdal_path(path) if virtual else Path(path)
    if not virtual:
        try:
            mode = p.stat().st_mode
        except OSError:
            raise InvalidDEMError(f"{where}: no such file") from None
        if stat.S_ISDIR(mode):
            raise InvalidDEMError(f"{where}: is a folder, not a raster file")
        if not stat.S_ISREG(mode):
            raise InvalidDEMError(f"{where}: is not a regular file")

    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError
    from rasterio.windows import Window

    with georef.quiet_gdal(), warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        try:
            ds = rasterio.open(p)
        except (RasterioError, OSError) as err:
            if remote.is_remote(path):
                raise InvalidDEMError(f"{where}: cannot open the raster at this URL (no server, a missing file, "
                                      f"refused access, or not a raster: {_one_line(err)[:160]})") from err
            raise InvalidDEMError(f"{where}: not a raster GDAL can read ({_one_line(err)[:160]})") from err
        except UnicodeDecodeError as err:  # rasterio decodes the CRS on open
            raise InvalidDEMError(f"{where}: the raster's CRS (or other metadata) is not valid UTF-8 text") from err
        with ds:
            if band > ds.count:
                raise InvalidDEMError(f"{where}: band {band} does not exist (the file has "
                                      f"{ds.count} band{'s' if ds.count != 1 else ''})")
            h_full, w_full = ds.height, ds.width
            dtype = ds.dtypes[band - 1]
            check_band_dtype(dtype, band, where)
            (r0, r1), (c0, c1) = _window_bounds(window, h_full, w_full, where)
            check_read_size(r1 - r0, c1 - c0, dtype, where)
            if ds.driver == "AAIGrid" and not virtual:
                check_ascii_grid(p, h_full, w_full, where)
            ovr = None
            if overviews and shape_out is not None:
                ovr = choose_overview(p, ds, band, (r0, r1), (c0, c1), shape_out, square)
            if ovr is not None:
                elev, valid = read_overview(p, ds, band, ovr, shape_out, resampling, where)
            else:
                win = Window.from_slices((r0, r1), (c0, c1))
                try:
                    data = ds.read(band, window=win, masked=True)
                except (RasterioError, OSError) as err:
                    raise InvalidDEMError(f"{where}: cannot read band {band}: the file is damaged or "
                                          f"truncated ({_one_line(err)[:160]})") from err
            try:
                crs = _crs_string(ds.crs)
            except Exception as err:  # noqa: BLE001 - e.g. a CRS tag that is not UTF-8
                raise InvalidDEMError(f"{where}: the raster's CRS cannot be read ({type(err).__name__}: "
                                      f"{_one_line(err)[:120]})") from err
            georeferenced = crs is not None or not ds.transform.is_identity
            transform = _sub_transform(tuple(ds.transform)[:6], r0, c0, 1, 1) if georeferenced else None
            nodata = ds.nodatavals[band - 1]
    if transform is not None:
        try:
            check_transform(transform, "the raster's transform")
        except InvalidParameterError as err:
            raise InvalidDEMError(f"{where}: {err}") from None

    if ovr is None:
        elev, valid = elevations(data, nodata, dtype)
        check_elevations(elev, valid, where, (r0, c0))
        h, w = elev.shape
    else:
        h, w = r1 - r0, c1 - c0
    if h * w < 2:
        raise InvalidDEMError(f"{where}: the raster{' window' if window is not None else ''} is {h}x{w}; "
                              f"a DEM needs at least 2 cells")
    if not valid.any():
        raise InvalidDEMError(f"{where}: band {band} has no valid cell (every cell is nodata)")

    steps = [f"band {band}"]
    if window is not None:
        steps.append(f"window rows {r0}:{r1} cols {c0}:{c1}")
    cr0 = cc0 = 0
    if shape_out is not None:
        if square:
            side = min(h, w)
            n = shape_out[0]
            if n > side:
                raise InvalidDEMError(f"{where}: size {n} is larger than the raster ({h}x{w}); "
                                      f"the largest is {side} (terrainnav never upsamples)")
            cr0, cc0, side = square_crop(h, w)
            if (h, w) != (side, side):
                if ovr is None:
                    elev, valid = elev[cr0:cr0 + side, cc0:cc0 + side], valid[cr0:cr0 + side, cc0:cc0 + side]
                steps.append(f"centre-cropped {h}x{w} to {side}x{side} (rows {cr0}:{cr0 + side} "
                             f"cols {cc0}:{cc0 + side})")
                h = w = side
        elif shape_out[0] > h or shape_out[1] > w:
            raise InvalidDEMError(f"{where}: size {shape_out[0]}x{shape_out[1]} is larger than the raster "
                                  f"({h}x{w}) (terrainnav never upsamples)")
        if ovr is not None:
            oh, ow = ovr["shape"]
            steps.append(f"resampled {h}x{w} to {shape_out[0]}x{shape_out[1]} ({resampling} of valid cells "
                         f"of the {oh}x{ow} overview)")
        elif shape_out != (h, w):
            fn = resample_average if resampling == "average" else resample_nearest
            elev, valid = fn(elev, valid, shape_out)
            steps.append(f"resampled {h}x{w} to {shape_out[0]}x{shape_out[1]} ({resampling} of valid cells)")
    sy, sx = h / elev.shape[0], w / elev.shape[1]
    if transform is not None:
        transform = _sub_transform(transform, cr0, cc0, sy, sx)
    if int(valid.sum()) < 2:
        raise InvalidDEMError(f"{where}: only one valid cell{' after resampling' if shape_out else ''}; "
                              f"a DEM needs at least 2")
    if transform is None:
        cell = (1.0, 1.0)
    else:
        try:
            cell = cell_size_metres(transform, elev.shape, crs, where=where)
        except ValueError as err:
            raise InvalidDEMError(f"{where}: {err}") from err
    if hr is None:
        heights = elev.copy()
    else:
        try:
            heights = normalise_heights(elev, valid, hr)
        except ValueError as err:
            raise InvalidDEMError(f"{where}: {err}") from err
    meta = {
        "path": where, "band": int(band), "dtype": str(dtype),
        "nodata": None if nodata is None or not math.isfinite(nodata) else float(nodata),
        "source_shape": [int(h_full), int(w_full)],
        "window": None if window is None else [[r0, r1], [c0, c1]],
        "crop": None,
        "size": None if shape_out is None else list(shape_out),
        "resampling": resampling if shape_out is not None else None,
        "geographic": bool(georef.is_geographic(crs)),
        "georeferenced": transform is not None,
    }
    if shape_out is not None and square:  # rows/cols of the (windowed) raster kept by the crop
        meta["crop"] = [[cr0, cr0 + h], [cc0, cc0 + w]]
    if ovr is not None:
        meta["overview"] = {"level": ovr["level"], "shape": list(ovr["shape"]), "window": ovr["window"]}
    return Terrain(heights=np.ascontiguousarray(heights), valid=np.ascontiguousarray(valid),
                   elevation=np.ascontiguousarray(elev), cell_size=cell, transform=transform, crs=crs,
                   height_range=hr, source=f"{where} ({', '.join(steps)})", meta=meta)


def _one_line(err) -> str:
    """The error's message on one line, with its cause when it only points there."""
    msg = " ".join(str(err).split())
    cause = err.__cause__ or err.__context__
    if cause is not None and str(cause).strip() and ("previous exception" in msg or not msg):
        msg = " ".join(str(cause).split())
    return msg
