"""One HTTP download to a file, with a timeout, retries of a server that is down, and a progress bar.

:func:`download` streams a ``GET`` into a file and returns the bytes it
wrote.  A connection that fails, a timeout, a 5xx or 429 status, or a body
shorter than its ``Content-Length`` is tried again, up to ``retries`` more
times with a growing pause; any other status is final.  Every failure is a
:class:`~terrainnav.errors.DownloadError` whose one-line message gives the
server's own words (tags stripped) and, for the retried kinds, the number of
attempts.  The URL is never in a message: it may hold a key.
"""

from __future__ import annotations

import html
import http.client
import re
import socket
import time
import urllib.error
import urllib.request

from .errors import DownloadError

#: Seconds before the first retry; each later pause doubles, up to :data:`MAX_PAUSE`.
RETRY_DELAY = 1.0
MAX_PAUSE = 8.0
#: Bytes per read of the body.
CHUNK = 1 << 16
#: Characters of a server's message kept in an error.
MESSAGE_CHARS = 160


class HTTPStatus(DownloadError):
    """A final HTTP status: ``status`` and the server's ``message``."""

    def __init__(self, status, message):
        super().__init__(f"HTTP {status}: {message}" if message else f"HTTP {status}")
        self.status, self.message = status, message


class _Retry(Exception):
    """A failure worth another attempt (its text says what happened)."""


def server_message(body: bytes, limit=MESSAGE_CHARS) -> str:
    """The text of an error body on one line: tags, entities and a leading ``Error:`` removed.

    >>> server_message(b"<error>Error: The maximum area for SRTMGL3 is 4,050,000 km2.</error>")
    'The maximum area for SRTMGL3 is 4,050,000 km2.'
    >>> server_message(b"<html><head><title>Oops</title><style>p{}</style></head><body><p>Down &amp; out</p></body></html>")
    'Oops Down & out'
    """
    text = body[:20000].decode("utf-8", "replace")
    text = re.sub(r"(?is)<(script|style)\b.*?</\1>", " ", text)
    text = html.unescape(re.sub(r"(?s)<[^>]*>", " ", text))
    text = " ".join(text.split())
    text = re.sub(r"^(error\s*:\s*)+", "", text, flags=re.I)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def download(url, fh, *, timeout=60.0, retries=3, progress=False, desc="download", headers=None):
    """Stream ``url`` into the binary file ``fh``; return ``(bytes written, content type, attempts)``.

    ``fh`` is truncated before each attempt.  Raises :class:`HTTPStatus` for a
    final status and :class:`DownloadError` when every attempt failed.
    """
    attempts = retries + 1
    last = ""
    for attempt in range(1, attempts + 1):
        fh.seek(0)
        fh.truncate()
        try:
            n, ctype = _once(url, fh, timeout, progress, desc, headers or {})
            return n, ctype, attempt
        except _Retry as err:
            last = str(err)
        if attempt < attempts:
            time.sleep(min(RETRY_DELAY * 2 ** (attempt - 1), MAX_PAUSE))
    tries = f"{attempts} attempt{'s' if attempts != 1 else ''}"
    raise DownloadError(f"{last} ({tries}; --retries sets how many)")


def _once(url, fh, timeout, progress, desc, headers):
    req = urllib.request.Request(url, headers=headers)
    try:
        resp = urllib.request.urlopen(req, timeout=timeout)
    except urllib.error.HTTPError as err:
        body = _read_quietly(err)
        msg = server_message(body) or (err.reason or "")
        if err.code >= 500 or err.code == 429:
            raise _Retry(f"the server answered HTTP {err.code}" + (f": {msg}" if msg else "")) from None
        raise HTTPStatus(err.code, msg) from None
    except urllib.error.URLError as err:
        reason = err.reason
        if isinstance(reason, (TimeoutError, socket.timeout)):
            raise _Retry(f"no answer within {timeout:g} s (timeout)") from None
        raise _Retry(f"cannot reach the server ({_reason(reason)})") from None
    except (TimeoutError, socket.timeout):
        raise _Retry(f"no answer within {timeout:g} s (timeout)") from None
    except (http.client.HTTPException, ConnectionError, OSError) as err:
        raise _Retry(f"cannot reach the server ({_reason(err)})") from None
    with resp:
        length = resp.headers.get("Content-Length")
        total = int(length) if length and length.isdigit() else None
        ctype = resp.headers.get("Content-Type", "")
        n = 0
        bar = _bar(total, desc, progress)
        try:
            while True:
                try:
                    chunk = resp.read(CHUNK)
                except http.client.IncompleteRead as err:
                    fh.write(err.partial)
                    n += len(err.partial)
                    raise _Retry(_truncated(n, total)) from None
                except (TimeoutError, socket.timeout):
                    raise _Retry(f"the download stalled for {timeout:g} s after {n} bytes (timeout)") from None
                except (ConnectionError, OSError, http.client.HTTPException) as err:
                    raise _Retry(f"the connection broke after {n} bytes ({_reason(err)})") from None
                if not chunk:
                    break
                fh.write(chunk)
                n += len(chunk)
                if bar is not None:
                    bar.update(len(chunk))
        finally:
            if bar is not None:
                bar.close()
    if total is not None and n < total:
        raise _Retry(_truncated(n, total))
    fh.flush()
    return n, ctype


def _truncated(n, total):
    return f"the download was truncated: {n} of {total if total is not None else '?'} bytes arrived"


def _reason(err) -> str:
    text = " ".join(str(getattr(err, "strerror", None) or err).split())
    return text[:MESSAGE_CHARS] or type(err).__name__


def _read_quietly(err) -> bytes:
    try:
        return err.read() or b""
    except Exception:  # noqa: BLE001 - an error body that cannot be read is just not shown
        return b""


def _bar(total, desc, progress):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="B", unit_scale=True, unit_divisor=1024, leave=False)
