"""A DEM of a lon/lat box from OpenTopography's global DEM API, cached, checked, written atomically.

:func:`fetch_dem` asks ``API_URL?demtype=..&south=..&north=..&west=..&east=..
&outputFormat=GTiff&API_Key=..`` for one of :data:`DATASETS`, after refusing a
box over the dataset's area limit (the API's own limits, measured as the API
measures them, :func:`bbox_area_km2`).  The answer is streamed to a temporary
file (:mod:`terrainnav._download`: timeout, retries, progress bar), checked to
be a readable raster covering the box (:func:`check_raster`), kept in the
user cache (``$XDG_CACHE_HOME/terrainnav/dem``, else ``~/.cache/terrainnav/dem``)
under its ``(dataset, box)`` and copied to the output by a rename.  A failure
at any step leaves neither the output nor a cache entry behind.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .errors import DownloadError, InvalidParameterError

#: The global DEM endpoint of OpenTopography's API.
API_URL = "https://portal.opentopography.org/API/globaldem"
#: Environment variable holding the API key.
KEY_ENV = "OPENTOPOGRAPHY_API_KEY"
#: Where a key is requested.
KEY_HELP = "a free key comes with an OpenTopography account: portal.opentopography.org, myOpenTopo, Request API Key"


@dataclass(frozen=True)
class Dataset:
    """One ``demtype`` of the API: what it is, its cell size, its licence and its area limit (km²)."""

    title: str
    resolution: str
    licence: str
    max_km2: float


_SMALL, _SRTM3, _COARSE, _GEDI = 450_000, 4_050_000, 125_000_000, 500_000_000
#: The API's datasets (``demtype``), with its per-dataset area limits.
DATASETS = {
    "SRTMGL3": Dataset("SRTM GL3, NASA (DEM)", "3 arc-seconds (~90 m)", "public domain", _SRTM3),
    "SRTMGL1": Dataset("SRTM GL1, NASA (DEM)", "1 arc-second (~30 m)", "public domain", _SMALL),
    "SRTMGL1_E": Dataset("SRTM GL1 ellipsoidal heights, NASA", "1 arc-second (~30 m)", "public domain", _SMALL),
    "NASADEM": Dataset("NASADEM, NASA (reprocessed SRTM, DEM)", "1 arc-second (~30 m)", "public domain", _SMALL),
    "COP30": Dataset("Copernicus GLO-30, ESA (DSM)", "1 arc-second (~30 m)",
                     "Copernicus DEM licence (free, with attribution)", _SMALL),
    "COP90": Dataset("Copernicus GLO-90, ESA (DSM)", "3 arc-seconds (~90 m)",
                     "Copernicus DEM licence (free, with attribution)", _SRTM3),
    "AW3D30": Dataset("ALOS World 3D, JAXA (DSM)", "1 arc-second (~30 m)", "JAXA terms of use (free, with attribution)",
                      _SMALL),
    "AW3D30_E": Dataset("ALOS World 3D ellipsoidal heights, JAXA", "1 arc-second (~30 m)",
                        "JAXA terms of use (free, with attribution)", _SMALL),
    "EU_DTM": Dataset("EU DTM, OpenGeoHub (Europe, DTM)", "30 m", "CC BY 4.0", _SMALL),
    "SRTM15Plus": Dataset("SRTM15+ V2.1, land and bathymetry", "15 arc-seconds (~500 m)", "public domain", _COARSE),
    "GEBCOIceTopo": Dataset("GEBCO, ice surface and bathymetry", "15 arc-seconds (~500 m)",
                            "public domain (with attribution)", _COARSE),
    "GEBCOSubIceTopo": Dataset("GEBCO, under-ice topography and bathymetry", "15 arc-seconds (~500 m)",
                               "public domain (with attribution)", _COARSE),
    "GEDI_L3": Dataset("GEDI L3 gridded ground elevation, NASA (DTM)", "1 km", "public domain", _GEDI),
}

#: km² per square degree in the API's measure of a box: its refusals name the
#: area of a box as (degrees of longitude) x (degrees of latitude) x this,
#: whatever the latitude (a 60 x 40 degree box is "29,549,914 km2").
KM2_PER_SQUARE_DEGREE = 29_549_914 / 2400


def dataset(name) -> str:
    """The API's name of dataset ``name`` (any case).

    >>> dataset("cop30"), dataset("SRTMGL1")
    ('COP30', 'SRTMGL1')
    """
    by_lower = {k.lower(): k for k in DATASETS}
    key = by_lower.get(str(name).strip().lower())
    if key is None:
        raise InvalidParameterError(f"--dem {name!r}: not a dataset of the API; choose one of {', '.join(DATASETS)}")
    return key


def bbox_area_km2(bbox) -> float:
    """The area of a lon/lat box as the API measures it (:data:`KM2_PER_SQUARE_DEGREE`).

    >>> round(bbox_area_km2((10, 5, 70, 45)))
    29549914
    """
    w, s, e, n = bbox
    return (e - w) * (n - s) * KM2_PER_SQUARE_DEGREE


def check_request(dem, bbox):
    """``(dataset name, bbox)`` checked: a known dataset, a lon/lat box on the globe, within the area limit."""
    from .regrid import check_bbox

    name = dataset(dem)
    w, s, e, n = check_bbox(bbox)
    if not (-180 <= w and e <= 180 and -90 <= s and n <= 90):
        raise InvalidParameterError(f"--bbox {w:g},{s:g},{e:g},{n:g}: longitudes must be within -180..180 and "
                                    f"latitudes within -90..90")
    area, limit = bbox_area_km2((w, s, e, n)), DATASETS[name].max_km2
    if area > limit:
        raise InvalidParameterError(f"--bbox {w:g},{s:g},{e:g},{n:g} is {area:,.0f} km2; the API serves at most "
                                    f"{limit:,.0f} km2 of {name} per request (split the box, or use a coarser dataset)")
    return name, (w, s, e, n)


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/terrainnav/dem``, or ``~/.cache/terrainnav/dem``."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "terrainnav" / "dem"


def cache_path(dem, bbox) -> Path:
    """The cache file of ``(dem, bbox)``: the dataset and the box's exact numbers in its name.

    >>> cache_path("COP30", (-84.3, 36.5, -84.2, 36.6)).name
    'COP30_-84.3_36.5_-84.2_36.6.tif'
    """
    return cache_dir() / f"{dem}_{'_'.join(repr(float(v)) for v in bbox)}.tif"


def request_url(api_url, dem, bbox, key) -> str:
    """The API request for ``dem`` over ``bbox``.

    >>> request_url("https://h/API/globaldem", "COP30", (-84.3, 36.5, -84.2, 36.6), "K")
    'https://h/API/globaldem?demtype=COP30&south=36.5&north=36.6&west=-84.3&east=-84.2&outputFormat=GTiff&API_Key=K'
    """
    from urllib.parse import urlencode

    w, s, e, n = bbox
    query = urlencode({"demtype": dem, "south": repr(s), "north": repr(n), "west": repr(w), "east": repr(e),
                       "outputFormat": "GTiff", "API_Key": key})
    return f"{api_url}{'&' if '?' in api_url else '?'}{query}"


def fetch_dem(bbox, dem, out, *, api_key=None, api_url=API_URL, cache=True, timeout=60.0, retries=3,
              progress=False) -> dict:
    """Write the ``dem`` raster of the lon/lat ``bbox`` (W, S, E, N) to ``out``.

    ``api_key`` (else :data:`KEY_ENV`) is needed only when the box is not in
    the cache (or ``cache=False``).  Returns ``path``, ``dataset``, ``bbox``,
    ``cached`` (served from the cache), ``bytes``, ``shape``, ``bounds``,
    ``crs`` and ``attempts`` (0 from the cache).

    Raises
    ------
    InvalidParameterError
        An unknown dataset, a bad or over-large box, no key.
    DownloadError
        The API refused the key (401/403) or the request (400, with its
        message), the server was down or too slow on every attempt, the body
        was truncated, or it is not a raster covering the box.
    """
    from ._io import atomic_path, check_output_path

    name, box = check_request(dem, bbox)
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise InvalidParameterError(f"--timeout must be a positive number of seconds, got {timeout!r}")
    if not (isinstance(retries, int) and 0 <= retries <= 100):
        raise InvalidParameterError(f"--retries must be a whole number 0..100, got {retries!r}")
    if not str(api_url).lower().startswith(("https://", "http://")):
        raise InvalidParameterError(f"--api-url must be an http:// or https:// URL, got {str(api_url)[:80]!r}")
    out = check_output_path(out)
    cached = cache_path(name, box)
    if cache and cached.is_file():
        try:
            info = check_raster(cached, box)
        except DownloadError:
            cached.unlink(missing_ok=True)  # a damaged entry is fetched again
        else:
            with atomic_path(out) as tmp:
                shutil.copyfile(cached, tmp)
            return {**info, "path": str(out), "dataset": name, "bbox": list(box), "cached": True, "attempts": 0}
    key = api_key or os.environ.get(KEY_ENV)
    if not key:
        raise InvalidParameterError(f"no OpenTopography API key: set {KEY_ENV} (or give --api-key); {KEY_HELP}")
    folder = cached.parent if cache else out.parent
    if cache:
        folder.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{name}.", suffix=".part.tif", dir=folder)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as fh:
            n, ctype, attempts = _get(request_url(api_url, name, box, key), fh, timeout, retries, progress, name)
        info = check_raster(tmp, box, ctype)
        if cache:
            os.replace(tmp, cached)
            with atomic_path(out) as dst:
                shutil.copyfile(cached, dst)
        else:
            with atomic_path(out) as dst:
                os.replace(tmp, dst)
    finally:
        tmp.unlink(missing_ok=True)
    return {**info, "path": str(out), "dataset": name, "bbox": list(box), "cached": False, "bytes": n,
            "attempts": attempts}


def _get(url, fh, timeout, retries, progress, name):
    from . import __version__
    from ._download import HTTPStatus, download

    try:
        return download(url, fh, timeout=timeout, retries=retries, progress=progress, desc=name,
                        headers={"User-Agent": f"terrainnav/{__version__}"})
    except HTTPStatus as err:
        said = f": {err.message}" if err.message else ""
        if err.status in (401, 403):
            raise DownloadError(f"the API refused the key (HTTP {err.status}{said}); check {KEY_ENV} or "
                                f"--api-key") from None
        if err.status == 400:
            raise DownloadError(f"the API refused the request (HTTP 400{said})") from None
        raise DownloadError(f"the API answered HTTP {err.status}{said}") from None
    except DownloadError as err:
        raise DownloadError(f"the API did not deliver {name}: {err}") from None


def check_raster(path, bbox, content_type="") -> dict:
    """``shape``, ``bounds``, ``crs`` and ``bytes`` of the raster at ``path``, after checking it is
    one GDAL reads whole, georeferenced, covering ``bbox`` (lon/lat) to within a cell."""
    import warnings

    import rasterio
    from rasterio.warp import transform_bounds

    from ._download import server_message
    from .georef import quiet_gdal

    head = Path(path).read_bytes()[:4096] if Path(path).stat().st_size else b""
    if not head or head.lstrip()[:1] in (b"<", b"{") or "html" in content_type.lower():
        what = "an empty answer" if not head else ("an HTML page" if b"<" in head[:64] else "a text page")
        said = server_message(head)
        raise DownloadError(f"the API sent {what}, not a raster" + (f": {said}" if said else ""))
    try:
        with quiet_gdal(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with rasterio.open(path) as ds:
                if ds.crs is None or ds.transform.is_identity:
                    raise DownloadError("the API sent a raster without georeferencing")
                for _, win in ds.block_windows(1):  # every block decodes: not truncated inside
                    ds.read(1, window=win)
                shape, crs = (ds.height, ds.width), ds.crs
                bounds = transform_bounds(crs, "EPSG:4326", *ds.bounds, densify_pts=21)
                cell = max(abs(ds.transform.a), abs(ds.transform.e))
                if not crs.is_geographic:
                    cell = cell / 111_000.0 * max(crs.linear_units_factor[1], 1e-9)
    except DownloadError:
        raise
    except Exception as err:  # noqa: BLE001 - anything GDAL cannot read is a broken download
        msg = " ".join(str(err).split())[:160]
        raise DownloadError(f"the API's answer is not a raster GDAL can read whole ({msg})") from None
    w, s, e, n = bbox
    tol = 1.01 * cell
    if bounds[0] > w + tol or bounds[1] > s + tol or bounds[2] < e - tol or bounds[3] < n - tol:
        raise DownloadError(f"the raster covers lon {bounds[0]:.5f}..{bounds[2]:.5f}, lat {bounds[1]:.5f}.."
                            f"{bounds[3]:.5f}, not the box {w:g},{s:g},{e:g},{n:g}")
    return {"shape": list(shape), "bounds": [float(v) for v in bounds], "crs": str(crs),
            "bytes": Path(path).stat().st_size}
