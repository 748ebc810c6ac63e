"""A real HTTP server on 127.0.0.1 for the remote-DEM tests: files by byte range, and a stand-in DEM API.

:class:`Loopback` serves, from a folder,

- ``/files/NAME`` (and ``/BUCKET/NAME`` for GDAL's ``/vsis3/`` pointed at it):
  ``HEAD`` with ``Content-Length`` and ``Accept-Ranges``, ``GET`` whole (200)
  or one byte range (``Range: bytes=a-b`` -> 206 with ``Content-Range``);
  the bytes sent per path are counted;
- ``/API/globaldem?demtype=..&south=..&north=..&west=..&east=..&API_Key=..``:
  the source raster clipped to the box (every cell that touches it) as a
  GeoTIFF, or, by :attr:`Loopback.mode`, what a failing service answers:
  ``"401"``/``"403"`` (key refused), ``"400"`` (bad area), ``"503"`` (down),
  ``"html"`` (an HTML page with status 200), ``"truncated"`` (half the body
  of a longer ``Content-Length``), ``"slow"`` (no answer for
  :attr:`Loopback.delay` seconds).

Only loopback is ever contacted: :func:`isolated_gdal_env` gives the
environment the tests run GDAL and urllib in.
"""

from __future__ import annotations

import re
import threading
import time
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

MESSAGES = {
    "401": "Error: Invalid API key",
    "403": "Error: This API key is not authorised for this dataset",
    "400": "Error: The maximum area for COP30 is 450,000 km2. The selected area is 600,000 km2",
    "503": "Service Temporarily Unavailable",
}


class Loopback:
    """The server (see the module docstring); :meth:`close` stops it."""

    def __init__(self, root: Path, api_source: Path | None = None):
        self.root = Path(root)
        self.api_source = api_source
        self.mode = "ok"
        self.delay = 2.0
        self.sent = {}
        self.requests = []
        self.api_calls = 0
        self._lock = threading.Lock()
        handler = type("Handler", (_Handler,), {"server_state": self})
        self.httpd = _QuietServer(("127.0.0.1", 0), handler)
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
        self.thread.start()

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def url(self, name: str) -> str:
        return f"{self.base}/files/{name}"

    @property
    def api_url(self) -> str:
        return f"{self.base}/API/globaldem"

    def bytes_sent(self, name: str) -> int:
        return sum(n for path, n in self.sent.items() if path.endswith("/" + name))

    def reset_counts(self):
        with self._lock:
            self.sent.clear()
            self.requests.clear()

    def count(self, path, n):
        with self._lock:
            self.sent[path] = self.sent.get(path, 0) + n

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=5)


class _QuietServer(ThreadingHTTPServer):
    def handle_error(self, request, client_address):  # a client that hangs up early is expected here
        pass


class _Handler(BaseHTTPRequestHandler):
    server_state: Loopback
    protocol_version = "HTTP/1.1"

    def log_message(self, *args):  # keep pytest's output clean
        pass

    # -- files ----------------------------------------------------------------
    def _file(self):
        path = urllib.parse.urlparse(self.path).path
        parts = [p for p in path.split("/") if p]
        if len(parts) != 2 or parts[1] in ("..", "."):
            return None
        f = self.server_state.root / parts[1]
        return f if f.is_file() else None

    def do_HEAD(self):
        self.server_state.requests.append(("HEAD", self.path, None))
        if self.path.startswith("/API/"):
            self._send(405, b"", "text/plain", head=True)
            return
        f = self._file()
        if f is None:
            self._send(404, b"not found", "text/plain", head=True)
            return
        self.send_response(200)
        self.send_header("Content-Length", str(f.stat().st_size))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Type", "image/tiff")
        self.end_headers()

    def do_GET(self):
        rng = self.headers.get("Range")
        self.server_state.requests.append(("GET", self.path, rng))
        if self.path.startswith("/API/globaldem"):
            self._api()
            return
        f = self._file()
        if f is None:
            self._send(404, b"not found", "text/plain")
            return
        data = f.read_bytes()
        size = len(data)
        if rng:
            m = re.fullmatch(r"bytes=(\d+)-(\d*)", rng.strip())
            if not m or int(m.group(1)) >= size:
                self.send_response(416)
                self.send_header("Content-Range", f"bytes */{size}")
                self.send_header("Content-Length", "0")
                self.end_headers()
                return
            a = int(m.group(1))
            b = min(int(m.group(2)) if m.group(2) else size - 1, size - 1)
            body = data[a:b + 1]
            self.send_response(206)
            self.send_header("Content-Range", f"bytes {a}-{b}/{size}")
        else:
            body = data
            self.send_response(200)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Type", "image/tiff")
        self.end_headers()
        self.wfile.write(body)
        self.server_state.count(urllib.parse.urlparse(self.path).path, len(body))

    # -- the DEM API --------------------------------------------------------------
    def _api(self):
        st = self.server_state
        st.api_calls += 1
        q = dict(urllib.parse.parse_qsl(urllib.parse.urlparse(self.path).query))
        mode = st.mode
        if mode == "slow":
            time.sleep(st.delay)
            mode = "ok"
        if mode in MESSAGES:
            self._send(int(mode), MESSAGES[mode].encode(), "text/plain")
            return
        if mode == "html":
            self._send(200, b"<!DOCTYPE html><html><head><title>OpenTopography</title></head>"
                            b"<body><h1>Scheduled maintenance</h1><p>Back soon.</p></body></html>", "text/html")
            return
        if not q.get("API_Key"):
            self._send(401, b"Error: API key is required", "text/plain")
            return
        try:
            body = clip(st.api_source, *(float(q[k]) for k in ("west", "south", "east", "north")))
        except (KeyError, ValueError) as err:
            self._send(400, f"Error: {err}".encode(), "text/plain")
            return
        if mode == "truncated":
            self.send_response(200)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Content-Type", "application/octet-stream")
            self.end_headers()
            self.wfile.write(body[:len(body) // 2])
            self.wfile.flush()
            self.close_connection = True
            return
        self._send(200, body, "application/octet-stream")

    def _send(self, status, body, ctype, head=False):
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        if not head:
            self.wfile.write(body)


def clip(source, west, south, east, north) -> bytes:
    """The cells of ``source`` (a lon/lat raster) that touch the box, as GeoTIFF bytes."""
    import math

    import rasterio
    from rasterio.io import MemoryFile
    from rasterio.transform import Affine
    from rasterio.windows import Window

    with rasterio.open(source) as ds:
        a, _, c, _, e, f = tuple(ds.transform)[:6]  # north-up: by hand, no warnings from this thread
        c0, c1 = max(0, math.floor((west - c) / a + 1e-9)), min(ds.width, math.ceil((east - c) / a - 1e-9))
        r0, r1 = max(0, math.floor((north - f) / e + 1e-9)), min(ds.height, math.ceil((south - f) / e - 1e-9))
        if r1 <= r0 or c1 <= c0:
            raise ValueError("the selected area holds no data")
        w = Window.from_slices((r0, r1), (c0, c1))
        data = ds.read(1, window=w)
        prof = {"driver": "GTiff", "width": c1 - c0, "height": r1 - r0, "count": 1, "dtype": data.dtype.name,
                "crs": ds.crs, "transform": Affine(a, 0.0, c + c0 * a, 0.0, e, f + r0 * e), "nodata": ds.nodata, "compress": "deflate"}
    with MemoryFile() as mem:
        with mem.open(**prof) as out:
            out.write(data, 1)
        return mem.read()


#: Environment variables that could send a request anywhere but loopback.
_OUTWARD = ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "FTP_PROXY", "GDAL_HTTP_PROXY", "GDAL_HTTPS_PROXY",
            "CURL_CA_BUNDLE")


def isolated_gdal_env(monkeypatch, server: Loopback, cache_dir: Path):
    """GDAL and urllib see only ``server``: no proxies, no AWS credentials or config,
    ``/vsis3/`` pointed at the server over plain HTTP, the cache in ``cache_dir``."""
    import os

    for name in list(os.environ):
        if name.startswith("AWS_") or name.upper() in _OUTWARD or name.lower().endswith("_proxy"):
            monkeypatch.delenv(name, raising=False)
    env = {
        "NO_PROXY": "*", "no_proxy": "*",
        "GDAL_DISABLE_READDIR_ON_OPEN": "EMPTY_DIR",
        "CPL_VSIL_CURL_ALLOWED_EXTENSIONS": ".tif,.tiff",
        "GDAL_HTTP_MAX_RETRY": "0",
        "GDAL_HTTP_TIMEOUT": "10",
        "AWS_NO_SIGN_REQUEST": "YES", "AWS_S3_ENDPOINT": f"127.0.0.1:{server.port}", "AWS_HTTPS": "NO",
        "AWS_VIRTUAL_HOSTING": "FALSE", "AWS_REGION": "us-east-1",
        "AWS_CONFIG_FILE": str(cache_dir / "no-aws-config"),
        "AWS_SHARED_CREDENTIALS_FILE": str(cache_dir / "no-aws-credentials"),
        "XDG_CACHE_HOME": str(cache_dir),
        "OPENTOPOGRAPHY_API_KEY": "test-key",
    }
    for k, v in env.items():
        monkeypatch.setenv(k, v)
