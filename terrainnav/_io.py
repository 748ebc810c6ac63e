"""Atomic output: write to a temporary file beside the target, rename on success.

A failed write leaves no partial file behind (DESIGN, "Rules of the house").
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def check_output_path(path) -> Path:
    """Refuse an output path whose folder does not exist (clear, early error)."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"{p}: output folder {parent} does not exist")
    if p.is_dir():
        raise IsADirectoryError(f"{p}: is a folder, not a file name")
    return p


@contextlib.contextmanager
def atomic_path(path, suffix=None):
    """Yield a temporary path next to ``path``; rename it over ``path`` on success.

    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> with atomic_path(os.path.join(d, "a.txt")) as tmp:
    ...     _ = open(tmp, "w").write("hi")
    >>> open(os.path.join(d, "a.txt")).read(), os.listdir(d)
    ('hi', ['a.txt'])
    """
    p = check_output_path(path)
    suffix = p.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".part{suffix}", dir=p.parent or ".")
    os.close(fd)
    try:
        yield tmp
        # mkstemp creates 0600 files; give the result the permissions open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path, mode="w", **kw):
    """``open`` that only creates ``path`` if the ``with`` block succeeds."""
    with atomic_path(path) as tmp:
        with open(tmp, mode, **kw) as fh:
            yield fh


def read_json(path, what: str, error=ValueError):
    """Parse the JSON file ``path``; failures raise ``error`` naming the file and ``what`` it holds."""
    import json

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise error(f"{p}: cannot read {what}: {err.strerror or err}") from err
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise error(f"{p}: not JSON ({err.msg} at line {err.lineno})") from err
