"""``make reproduce``: every experiment of ``docs/reproduction.md`` in full, then its tables rewritten.

:data:`RUNS` is the one list of the runs: a folder under the runs directory
and the ``terrainnav experiment`` arguments that fill it.  :func:`reproduce`
runs each as its own ``terrainnav`` process (so its ``run.json`` names the
command that made it), then :func:`terrainnav.experiments.report.render`
rewrites the document's marked tables from the folders' records.

``python -m terrainnav.experiments.reproduce [DOC] [--runs DIR] [--jobs N]
[--only NAME,...] [--quick]``.  ``--quick`` runs every experiment's reduced
variant into a temporary folder (unless ``--runs`` is given) and renders a
temporary copy of ``DOC``, never ``DOC`` itself; it prints the copy's path.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .report import render

#: ``(folder, experiment arguments)`` of every run, in the order ``make reproduce`` runs them.
RUNS = (
    ("plateau", ("plateau",)),
    ("plateau-code", ("plateau", "--preset", "code")),
    ("procedural", ("procedural",)),
    ("procedural-code", ("procedural", "--preset", "code")),
    ("terrain", ("terrain",)),
    ("terrain-code", ("terrain", "--preset", "code")),
    ("ablation", ("ablation",)),
    ("ablation-code", ("ablation", "--preset", "code")),
    ("waypoints", ("waypoints",)),
    ("baselines", ("baselines",)),
)


def commands(runs_dir, *, quick=False, jobs=1, only=None) -> list:
    """``(folder, argv)`` of each run (``argv`` after the program name), in :data:`RUNS` order.

    ``only``: folder names to keep (all by default); an unknown name is refused.

    >>> commands("runs", only=["ablation"])[0][1]
    ['experiment', 'ablation', '--out', 'runs/ablation', '--jobs', '1', '--no-progress']
    """
    from ..errors import InvalidParameterError

    names = [name for name, _ in RUNS]
    if only is not None:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise InvalidParameterError(f"unknown run(s) {', '.join(unknown)}; choose from {', '.join(names)}")
    out = []
    for name, args in RUNS:
        if only is not None and name not in only:
            continue
        argv = ["experiment", *args, "--out", str(Path(runs_dir) / name), "--jobs", str(int(jobs)), "--no-progress"]
        out.append((name, argv + (["--quick"] if quick else [])))
    return out


def run_command(argv) -> int:
    """Run ``terrainnav ARGV`` in a process of its own; its exit status."""
    return subprocess.run([sys.executable, "-m", "terrainnav.cli.main", *argv], check=False).returncode


def reproduce(runs_dir, doc, *, quick=False, jobs=1, only=None, out=None, runner=run_command, log=None) -> dict:
    """Run :data:`RUNS` into ``runs_dir``, then render ``doc`` (into ``out``, default ``doc``) from them.

    ``runner(argv) -> exit status`` runs one command (default: a process of
    its own).  A run that fails is reported on ``log`` (default stderr) and
    the rest go on; its blocks are rendered from what its folder holds, if
    anything.  Returns ``{"failed": [folder, ...], "blocks": {block: status}}``.
    """
    log = sys.stderr if log is None else log
    failed = []
    for name, argv in commands(runs_dir, quick=quick, jobs=jobs, only=only):
        print(f"reproduce: terrainnav {' '.join(argv)}", file=log, flush=True)
        rc = runner(argv)
        if rc != 0:
            failed.append(name)
            print(f"reproduce: run {name} failed (exit status {rc})", file=log, flush=True)
    blocks = render(doc, runs_dir, out=out, log=log)
    return {"failed": failed, "blocks": blocks}


def main(argv=None) -> int:
    """The command line of :func:`reproduce`; exit status 1 when a run failed."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m terrainnav.experiments.reproduce",
                                 description="Run the experiments of docs/reproduction.md and rewrite its tables.")
    ap.add_argument("doc", nargs="?", default="docs/reproduction.md")
    ap.add_argument("--runs", default=None, help="runs folder (default runs/, or a temporary one with --quick)")
    ap.add_argument("--jobs", type=int, default=1, choices=range(1, 1025), metavar="N")
    ap.add_argument("--only", default=None, help="comma-separated run folders to run (all by default)")
    ap.add_argument("--quick", action="store_true", help="reduced runs; render a temporary copy of DOC")
    a = ap.parse_args(argv)
    only = a.only.split(",") if a.only else None
    doc, out = Path(a.doc), None
    runs = Path(a.runs) if a.runs else (Path(tempfile.mkdtemp(prefix="reproduce-")) if a.quick else Path("runs"))
    if a.quick:
        out = Path(tempfile.mkdtemp(prefix="reproduce-doc-")) / doc.name
        shutil.copyfile(doc, out)
    result = reproduce(runs, out if out is not None else doc, quick=a.quick, jobs=a.jobs, only=only)
    for name, status in result["blocks"].items():
        print(f"{name}: {status}")
    if out is not None:
        print(f"runs in {runs}; document rendered into {out}")
    return 1 if result["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
