"""``terrainnav info`` and ``terrainnav preview`` of a DEM (a file or a URL) rather than a map file.

:func:`dem_info` describes a raster as ``rio info`` / ``gdalinfo`` would, in
the terms a map is built from: cells, CRS, lon/lat bounds, cell size in
metres, tiles and overviews (a cloud-optimised GeoTIFF's layout), and, with
a ``bbox`` or ``size``, the window and the overview level a read would use
and how many of the file's tiles it touches.  It reads the header only.
:func:`dem_preview` builds the map of a DEM in memory (``size`` 64 unless
given, gate visibility, walking-time costs) and draws its visibility summary.
"""

from __future__ import annotations

import math
import stat
import warnings
from pathlib import Path

from . import georef, remote
from .errors import InvalidDEMError, InvalidParameterError

#: ``size`` of :func:`dem_preview` when none is given (the paper's grid).
PREVIEW_SIZE = 64


def is_map_file(path) -> bool:
    """True when ``path`` names a terrainnav map: an ``.npz`` name, or a regular file holding a zip archive.

    Anything else (a URL, a raster, a missing file without ``.npz``) is read as a DEM.
    """
    if remote.is_virtual(path):
        return False
    p = Path(path)
    if p.suffix.lower() == ".npz":
        return True
    try:
        if not stat.S_ISREG(p.stat().st_mode):
            return False
        with open(p, "rb") as fh:
            return fh.read(4) == b"PK\x03\x04"
    except OSError:
        return False


def dem_info(path, *, bbox=None, bbox_crs="EPSG:4326", size=None, band=1) -> dict:
    """What the raster at ``path`` holds and what a read of ``bbox`` / ``size`` would take (module docstring)."""
    where = str(path)
    try:
        return _dem_info(path, where, bbox, bbox_crs, size, band)
    except (InvalidDEMError, InvalidParameterError):
        raise
    except Exception as err:  # noqa: BLE001 - a hostile raster must never surface as a traceback
        msg = " ".join(str(err).split())[:160]
        raise InvalidDEMError(f"{where}: cannot describe the raster ({type(err).__name__}: {msg})") from err


def _dem_info(path, where, bbox, bbox_crs, size, band):
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    from ._dem_read import choose_overview
    from .dem import cell_size_metres, load_dem
    from .regrid import _bbox_window, check_bbox

    if bbox is not None:
        bbox = check_bbox(bbox)
    if size is not None and not (isinstance(size, int) and size >= 2):
        raise InvalidParameterError(f"--size must be a whole number >= 2, got {size!r}")
    src = remote.gdal_path(path)
    with remote.remote_env(path), georef.quiet_gdal(), warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        try:
            ds = rasterio.open(src if remote.is_virtual(path) else Path(path))
        except Exception:  # noqa: BLE001 - load_dem words the reason (missing, a folder, not a raster)
            load_dem(path, band=band)
            raise
        with ds:
            if band > ds.count:
                raise InvalidDEMError(f"{where}: band {band} does not exist (the file has {ds.count})")
            crs = None if ds.crs is None else (f"EPSG:{ds.crs.to_epsg()}" if ds.crs.to_epsg() else ds.crs.to_wkt())
            t = tuple(ds.transform)[:6]
            h, w = ds.height, ds.width
            info = {"dem": where, "remote": remote.is_remote(path), "driver": ds.driver, "shape": [h, w],
                    "bands": ds.count, "dtype": ds.dtypes[band - 1], "nodata": _num(ds.nodatavals[band - 1]),
                    "crs": crs, "transform": list(t), "block": list(ds.block_shapes[band - 1]),
                    "tiled": bool(ds.profile.get("tiled", False)), "overviews": list(ds.overviews(band)),
                    "layout": ds.tags(ns="IMAGE_STRUCTURE").get("LAYOUT"),
                    "compression": ds.compression.value if ds.compression else None}
            info["bounds"] = [float(v) for v in ds.bounds]
            if crs is not None:
                from rasterio.warp import transform_bounds

                info["lonlat_bounds"] = [float(v) for v in transform_bounds(ds.crs, "EPSG:4326", *ds.bounds,
                                                                            densify_pts=21)]
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    info["cell_m"] = [float(v) for v in cell_size_metres(t, (h, w), crs)]
            rows, cols = (0, h), (0, w)
            if bbox is not None:
                rows, cols = _bbox_window({"crs": crs, "transform": t, "shape": (h, w)}, bbox, bbox_crs, where)
                info["bbox"] = list(bbox)
                bh, bw = info["block"]
                info["window"] = {"rows": list(rows), "cols": list(cols),
                                  "shape": [rows[1] - rows[0], cols[1] - cols[0]],
                                  "blocks": _blocks(rows, bh) * _blocks(cols, bw),
                                  "blocks_total": math.ceil(h / bh) * math.ceil(w / bw)}
            if size is not None:
                side = min(rows[1] - rows[0], cols[1] - cols[0])
                if size > side:
                    raise InvalidDEMError(f"{where}: size {size} is larger than the {'window' if bbox else 'raster'}"
                                          f" ({side} cells on its shorter side; terrainnav never upsamples)")
                ovr = choose_overview(src, ds, band, rows, cols, (size, size), True)
                info["size"] = size
                info["overview"] = None if ovr is None else {"level": ovr["level"], "shape": list(ovr["shape"])}
    return info


def _blocks(span, block):
    return (span[1] - 1) // block - span[0] // block + 1


def _num(v):
    return None if v is None or not math.isfinite(v) else float(v)


def format_dem_info(s: dict) -> str:
    """The text of :func:`dem_info` (what ``terrainnav info DEM`` prints)."""
    h, w = s["shape"]
    nodata = "none" if s["nodata"] is None else f"{s['nodata']:g}"
    lines = [f"DEM {s['dem']}: {s['driver']}, {h} x {w} cells (rows x cols), {s['bands']} band"
             f"{'s' if s['bands'] != 1 else ''}, {s['dtype']}, nodata {nodata}"]
    if s["crs"] is None:
        lines.append("no CRS: its cell size in metres is unknown (build-graph needs --cell-size M)")
    else:
        crs = s["crs"] if len(s["crs"]) < 60 else s["crs"][:57] + "..."
        lines.append(f"CRS {crs}; cells {s['cell_m'][0]:.1f} x {s['cell_m'][1]:.1f} m (north-south x east-west"
                     f"{', at the centre' if georef.is_geographic(s['crs']) else ''})")
        b = s["lonlat_bounds"]
        lines.append(f"lon {b[0]:.5f}..{b[2]:.5f}, lat {b[1]:.5f}..{b[3]:.5f}")
    bh, bw = s["block"]
    layout = f"tiled {bh}x{bw}" if s["tiled"] else f"strips of {bh} row{'s' if bh != 1 else ''}"
    ovr = ", ".join(f"1/{f}" for f in s["overviews"]) or "none"
    cog = " (a cloud-optimised GeoTIFF)" if s.get("layout") == "COG" else ""
    lines.append(f"layout: {layout}, overviews {ovr}{cog}")
    if "window" in s:
        (r0, r1), (c0, c1) = s["window"]["rows"], s["window"]["cols"]
        lines.append(f"--bbox {','.join(f'{v:g}' for v in s['bbox'])}: rows {r0}:{r1}, cols {c0}:{c1} "
                     f"({r1 - r0} x {c1 - c0} cells), {s['window']['blocks']} of {s['window']['blocks_total']} blocks at full "
                     f"resolution")
    if "size" in s:
        o = s["overview"]
        src = "full resolution" if o is None else f"the {o['shape'][0]}x{o['shape'][1]} overview"
        lines.append(f"--size {s['size']}: read from {src}")
    return "\n".join(lines)


def dem_preview(dem, out, *, size=None, bbox=None, bbox_crs="EPSG:4326", k=5, looking=None) -> dict:
    """:func:`terrainnav.summary.visibility_preview` of the map of ``dem``, built in memory
    (``size`` cells a side, :data:`PREVIEW_SIZE` unless given; gate visibility; Tobler walking times)."""
    from .pipeline import build_map
    from .summary import _check_preview_path, visibility_preview_of

    _check_preview_path(out)
    m = build_map(dem, size=PREVIEW_SIZE if size is None else size, bbox=bbox, bbox_crs=bbox_crs,
                  require_crs=True, cost="tobler", visibility="gate", created_by="terrainnav preview")
    return visibility_preview_of(m, str(dem), out, k=k, looking=looking)
