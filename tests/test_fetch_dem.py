"""``terrainnav fetch-dem`` against a stand-in for OpenTopography's API on loopback: the clip, the cache,
and each way a download fails (exit 2, one line, no file left, nothing cached)."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from cli.clitools import assert_error, assert_ok, listing, run

BOX = (-84.30, 36.55, -84.20, 36.65)
BOX_ARG = ",".join(str(v) for v in BOX)


@pytest.fixture
def work(tmp_path, monkeypatch, loopback):
    import terrainnav._download as dl

    monkeypatch.setattr(dl, "RETRY_DELAY", 0.01)
    d = tmp_path / "work"
    d.mkdir()
    monkeypatch.chdir(d)
    return d


def _fetch(loopback, out, *extra):
    return run("fetch-dem", "--bbox", BOX_ARG, "--dem", "COP30", "-o", out, "--api-url", loopback.api_url,
               "--no-progress", *extra)


def _cache_files(tmp_path):
    return sorted(p.name for p in (tmp_path / "cache").rglob("*") if p.is_file())


def test_fetch_writes_the_clip_and_caches_it(loopback, work, tmp_path, jacksboro_cog, monkeypatch):
    import rasterio
    from rasterio.windows import from_bounds

    r = assert_ok(_fetch(loopback, work / "area.tif"))
    assert "wrote" in r.stdout and "downloaded" in r.stdout and loopback.api_calls == 1
    with rasterio.open(work / "area.tif") as got, rasterio.open(jacksboro_cog) as src:
        b, cell = got.bounds, src.transform.a
        assert b.left <= BOX[0] < b.left + cell and b.top >= BOX[3] > b.top - cell
        assert b.right >= BOX[2] > b.right - cell and b.bottom <= BOX[1] < b.bottom + cell
        win = from_bounds(*b, transform=src.transform).round_offsets().round_lengths()
        np.testing.assert_array_equal(got.read(1), src.read(1, window=win))
    assert len(_cache_files(tmp_path)) == 1 and _cache_files(tmp_path)[0].startswith("COP30_")
    # the same box again: from the cache, with no key and no call
    monkeypatch.delenv("OPENTOPOGRAPHY_API_KEY")
    r = assert_ok(_fetch(loopback, work / "again.tif"))
    assert "from the cache" in r.stdout and loopback.api_calls == 1
    assert (work / "again.tif").read_bytes() == (work / "area.tif").read_bytes()
    # --no-cache asks again
    assert_ok(_fetch(loopback, work / "third.tif", "--no-cache", "--api-key", "k"))
    assert loopback.api_calls == 2


def test_a_fetched_dem_builds_a_map(loopback, work):
    assert_ok(_fetch(loopback, work / "area.tif"))
    r = assert_ok(run("build-graph", work / "area.tif", "--size", 16, "-o", work / "area.npz", "--no-progress"))
    assert "16x16 grid" in r.stdout


def test_api_key_option_warns_that_it_is_visible(loopback, work):
    r = assert_ok(_fetch(loopback, work / "a.tif", "--api-key", "secret", "--no-cache"))
    assert "warning: --api-key is visible" in r.stderr and "secret" not in r.stderr + r.stdout


def _closed_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


FAILURES = {
    "no key": (None, ["--no-cache"], "no OpenTopography API key"),
    "401": ("401", [], "refused the key (HTTP 401: Invalid API key)"),
    "403": ("403", [], "refused the key (HTTP 403: This API key is not authorised"),
    "400": ("400", [], "refused the request (HTTP 400: The maximum area for COP30"),
    "server down (503)": ("503", ["--retries", "2"], "HTTP 503: Service Temporarily Unavailable (3 attempts"),
    "nothing listening": ("closed", ["--retries", "1"], "cannot reach the server"),
    "timeout": ("slow", ["--timeout", "0.3", "--retries", "1"], "within 0.3 s (timeout) (2 attempts"),
    "html page": ("html", [], "HTML page, not a raster: OpenTopography Scheduled maintenance Back soon."),
    "truncated": ("truncated", ["--retries", "1"], "truncated"),
}


@pytest.mark.parametrize("kind", sorted(FAILURES))
def test_each_failure_is_one_line_and_leaves_nothing(kind, loopback, work, tmp_path, monkeypatch):
    mode, extra, needle = FAILURES[kind]
    api = loopback.api_url
    if mode is None:
        monkeypatch.delenv("OPENTOPOGRAPHY_API_KEY")
    elif mode == "closed":
        api = f"http://127.0.0.1:{_closed_port()}/API/globaldem"
    else:
        loopback.mode = mode
        loopback.delay = 1.0
    before = listing(work)
    r = run("fetch-dem", "--bbox", BOX_ARG, "-o", work / "area.tif", "--api-url", api, "--no-progress", *extra)
    assert_error(r, needle, folder=work, before=before)
    assert "test-key" not in r.stderr
    assert _cache_files(tmp_path) == []
    if kind == "truncated":
        assert "of" in r.stderr and "bytes arrived (2 attempts" in r.stderr


def test_over_large_box_is_refused_before_any_call(loopback, work):
    before = listing(work)
    r = run("fetch-dem", "--bbox", "-10,40,0,50", "--dem", "cop30", "-o", work / "a.tif", "--api-url",
            loopback.api_url)
    assert_error(r, "km2; the API serves at most 450,000 km2 of COP30", folder=work, before=before)
    assert loopback.api_calls == 0
    assert_ok(run("fetch-dem", "--bbox", "-84.3,36.55,-84.2,36.65", "--dem", "srtmgl3", "-o", work / "b.tif",
                  "--api-url", loopback.api_url, "--no-progress"))


@pytest.mark.parametrize("box, needle", [("-84.2,36.5,-84.3,36.6", "west must be below east"),
                                         ("-84.3,nan,-84.2,36.6", "not a finite number"),
                                         ("-190,36.5,-84.2,36.6", "longitudes must be within -180..180"),
                                         ("1,2,3", "W,S,E,N")])
def test_bad_box(loopback, work, box, needle):
    before = listing(work)
    r = run("fetch-dem", "--bbox", box, "-o", work / "a.tif", "--api-url", loopback.api_url)
    assert_error(r, needle, folder=work, before=before)
    assert loopback.api_calls == 0


def test_a_damaged_cache_entry_is_fetched_again(loopback, work, tmp_path):
    from terrainnav.fetch import cache_path

    assert_ok(_fetch(loopback, work / "a.tif"))
    cache_path("COP30", BOX).write_bytes(b"II*\x00broken")
    r = assert_ok(_fetch(loopback, work / "b.tif"))
    assert "downloaded" in r.stdout and loopback.api_calls == 2
