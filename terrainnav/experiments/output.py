"""What an experiment writes into its folder: trials.csv, table.csv / table.md, run.json.

Numbers in the Markdown table are printed the way the paper prints them
(:func:`fmt`, :func:`fmt_mean_std`); ``table.csv`` keeps every value at full
precision.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

from .._io import atomic_open, jsonable
from ..records import csv_value, write_trials_csv


class Clock:
    """Wall time since construction (``seconds``), for ``run.json``."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())

    @property
    def seconds(self) -> float:
        return time.perf_counter() - self.t0


def prepare_out_dir(out_dir) -> Path:
    """Create ``out_dir`` (and parents); refuse a path that is a file."""
    p = Path(out_dir)
    if p.exists() and not p.is_dir():
        raise NotADirectoryError(f"{p}: exists and is not a folder")
    p.mkdir(parents=True, exist_ok=True)
    return p


def fmt(x, digits: int = 2) -> str:
    """A number the way the paper prints it: fixed ``digits`` decimals, '—' for NaN.

    >>> fmt(43.7512), fmt(float("nan")), fmt(11083.2, 0)
    ('43.75', '—', '11,083')
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{float(x):,.{digits}f}"


def fmt_mean_std(mean, std, digits: int = 2) -> str:
    """``'43.75 / 16.05'``.

    >>> fmt_mean_std(22, 0)
    '22.00 / 0.00'
    """
    return f"{fmt(mean, digits)} / {fmt(std, digits)}"


#: The two shortest-path baselines every gain is stated against: SP breaking ties among equal-cost
#: shortest paths by the searches' fixed rule, and at random (seeded per trial).
SP_BASELINES = ("sp", "sp:ties=random")


def gain_pct(base, x) -> float:
    """How much cheaper ``x`` is than ``base``, in percent of ``base`` (NaN without a base).

    >>> gain_pct(50.0, 40.0), gain_pct(40.0, 50.0)
    (20.0, -25.0)
    """
    if base is None or x is None or not base or base != base or x != x:
        return math.nan
    return (float(base) - float(x)) / float(base) * 100.0


def fmt_pct(x, digits: int = 1) -> str:
    """A gain in percent, signed: ``'+22.8 %'``, ``'−3.0 %'``, '—' for NaN."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    text = f"{float(x):+.{digits}f}"
    if float(text) == 0.0:
        text = f"{0.0:+.{digits}f}"  # a tiny loss rounds to +0.0, never to a signed zero
    return f"{text} %".replace("-", "−")


def run_counts(summary_row) -> dict:
    """A :func:`terrainnav.records.summarize` row in the tables' terms.

    ``n_runs`` (the paper's "Num. Runs": connected and reached), ``n_trials``,
    ``n_disconnected``, ``n_failed`` (connected but not reached; 0 without a
    step limit).

    >>> run_counts({"runs": 5, "disconnected": 2, "unreached": 1})
    {'n_runs': 4, 'n_trials': 7, 'n_disconnected': 2, 'n_failed': 1}
    """
    s = summary_row
    return {"n_runs": s["runs"] - s["unreached"], "n_trials": s["runs"] + s["disconnected"],
            "n_disconnected": s["disconnected"], "n_failed": s["unreached"]}


def write_trials(out_dir, records) -> Path:
    """``out_dir/trials.csv`` of the trial records (``\\n`` line ends)."""
    return write_trials_csv(records, Path(out_dir) / "trials.csv", line_end="\n")


def write_table(out_dir, rows, columns, *, title: str, notes=()) -> tuple:
    """``table.csv`` (raw values) and ``table.md`` (formatted like the paper).

    ``columns`` is a list of ``(key, header, formatter)``.  The Markdown shows
    those columns with their headers and formatters; the CSV holds those keys
    and then every other key of the rows, at full precision.  ``notes`` are
    lines printed under the Markdown table.
    """
    out = Path(out_dir)
    keys = [k for k, _, _ in columns]
    for r in rows:
        keys += [k for k in r if k not in keys]
    with atomic_open(out / "table.csv", "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(keys)
        for r in rows:
            w.writerow([csv_value(r.get(k, "")) for k in keys])
    md = markdown_table(rows, columns)
    text = f"# {title}\n\n{md}\n" + "".join(f"\n{n}\n" for n in notes)
    with atomic_open(out / "table.md", "w") as fh:
        fh.write(text)
    return out / "table.csv", out / "table.md"


def markdown_table(rows, columns) -> str:
    """A GitHub-flavoured Markdown table (no trailing newline)."""
    head = "| " + " | ".join(h for _, h, _ in columns) + " |"
    sep = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(_cell(r.get(k), f) for k, _, f in columns) + " |" for r in rows]
    return "\n".join([head, sep, *body])


def _cell(v, f):
    if v is None or v == "":
        return ""
    try:
        return f(v)
    except (TypeError, ValueError):
        return str(v)


def read_csv(path) -> list:
    """Rows of a CSV as dicts of strings (for tests and re-plotting)."""
    return list(csv.DictReader(io.StringIO(Path(path).read_text())))


def versions() -> dict:
    """Versions of Python, terrainnav and the libraries that shape the numbers."""
    import importlib.metadata as md

    out = {"python": platform.python_version(), "platform": platform.platform()}
    for name in ("terrainnav", "numpy", "scipy", "numba", "networkx", "matplotlib", "dask", "distributed"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            pass
    out["git"] = git_commit()
    return out


def git_commit():
    """The short commit of the checkout terrainnav runs from (None outside git)."""
    import subprocess

    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                           cwd=Path(__file__).resolve().parent, timeout=5)
        return r.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def write_run_json(out_dir, name: str, *, seed: int, quick: bool, options: dict, clock: Clock,
                   extra: dict | None = None) -> dict:
    """``run.json``: command, seed, options, versions, wall time; returns the dict."""
    info = {
        "experiment": name,
        "command": " ".join([Path(sys.argv[0]).name] + sys.argv[1:]) if sys.argv else "",
        "seed": int(seed),
        "quick": bool(quick),
        "options": jsonable(options),
        "started_utc": clock.started,
        "wall_time_s": round(clock.seconds, 3),
        "cpu_count": os.cpu_count(),
        "versions": versions(),
    }
    if extra:
        info.update(jsonable(extra))
    with atomic_open(Path(out_dir) / "run.json", "w") as fh:
        json.dump(info, fh, indent=2)
        fh.write("\n")
    return info
