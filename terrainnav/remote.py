"""Rasters that are not local files: URLs as GDAL virtual file system paths, and the GDAL options to read them.

``https://host/dem.tif`` is read through ``/vsicurl/`` (HTTP byte ranges), so
a cloud-optimised GeoTIFF gives only the tiles (and overview levels) a read
needs; ``s3://bucket/key`` through ``/vsis3/``, ``gs://bucket/key`` through
``/vsigs/``.  A path that already starts with ``/vsi`` is passed through.
GDAL's own configuration (``AWS_*``, ``GDAL_HTTP_*``, ``CPL_VSIL_CURL_*``
environment variables) applies as usual; :func:`remote_env` only fills in
defaults a user has not set.
"""

from __future__ import annotations

import contextlib
import os

#: URL scheme -> GDAL virtual file system prefix.
SCHEMES = {"http": "/vsicurl/", "https": "/vsicurl/", "s3": "/vsis3/", "gs": "/vsigs/"}

#: GDAL options for remote reads, used unless the environment sets them:
#: no directory listing on open (a COG needs no side-car file), a few
#: retries of a failed request, and a timeout on each.
REMOTE_DEFAULTS = {
    "GDAL_DISABLE_READDIR_ON_OPEN": "EMPTY_DIR",
    "GDAL_HTTP_MAX_RETRY": "3",
    "GDAL_HTTP_RETRY_DELAY": "1",
    "GDAL_HTTP_TIMEOUT": "60",
}


def scheme(path) -> str | None:
    """The URL scheme of ``path`` that :data:`SCHEMES` knows, or None (a local path).

    >>> scheme("https://example.org/a.tif"), scheme("S3://b/k.tif"), scheme("data/jacksboro.tif")
    ('https', 's3', None)
    """
    text = str(path)
    head, sep, _ = text.partition("://")
    if sep and head.lower() in SCHEMES:
        return head.lower()
    return None


def is_remote(path) -> bool:
    """True for a URL :data:`SCHEMES` knows or a GDAL network path (``/vsicurl/``, ``/vsis3/``, ...).

    >>> is_remote("https://example.org/a.tif"), is_remote("/vsis3/b/k.tif"), is_remote("/vsimem/x.tif")
    (True, True, False)
    """
    text = str(path)
    if scheme(text):
        return True
    return any(text.startswith(p) for p in set(SCHEMES.values()) | {"/vsiaz/", "/vsiadls/", "/vsioss/",
                                                                    "/vsiswift/", "/vsiwebhdfs/"})


def is_virtual(path) -> bool:
    """True for anything that is not a plain local file name: a URL or any ``/vsi...`` path."""
    return bool(scheme(path)) or str(path).startswith("/vsi")


def gdal_path(path) -> str:
    """The name GDAL opens for ``path``: a URL as a ``/vsi...`` path, anything else as text.

    >>> gdal_path("https://example.org/dem.tif"), gdal_path("s3://bucket/tiles/a.tif")
    ('/vsicurl/https://example.org/dem.tif', '/vsis3/bucket/tiles/a.tif')
    """
    text = str(path)
    s = scheme(text)
    if s is None:
        return text
    if s in ("http", "https"):
        return SCHEMES[s] + s + text[len(s):]
    return SCHEMES[s] + text.split("://", 1)[1]


@contextlib.contextmanager
def remote_env(path):
    """GDAL options for reading ``path``: :data:`REMOTE_DEFAULTS` (where the
    environment does not set them) for a remote path, nothing for a local one."""
    if not is_remote(path):
        yield
        return
    import rasterio

    opts = {k: v for k, v in REMOTE_DEFAULTS.items() if k not in os.environ}
    with rasterio.Env(**opts):
        yield
