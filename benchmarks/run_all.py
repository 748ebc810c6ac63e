"""Run every benchmark script's ``--quick`` mode, one child process each (``make bench``).

    python benchmarks/run_all.py [--only graph,planner,rpp,optimal,visibility,cumulative,tuning,baselines]

Each script prints its own figures; this prints a header per script, its wall
time, and exits non-zero when any script failed.  The full runs (what
docs/performance.md reports) are each script without ``--quick``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Short name -> script, in the order they run.
SCRIPTS = {
    "graph": "bench_graph.py",
    "planner": "bench_planner.py",
    "rpp": "bench_rpp.py",
    "optimal": "bench_optimal.py",
    "visibility": "bench_visibility.py",
    "cumulative": "bench_cumulative.py",
    "tuning": "tuning_study.py",
    "baselines": "bench_baselines.py",
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(SCRIPTS), help="comma-separated short names (default: all)")
    args = ap.parse_args(argv)
    names = [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in names if n not in SCRIPTS]
    if unknown:
        ap.error(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(SCRIPTS)}")
    failed = []
    for name in names:
        print(f"\n##### {SCRIPTS[name]} --quick", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.run([sys.executable, str(HERE / SCRIPTS[name]), "--quick"]).returncode
        print(f"##### {SCRIPTS[name]}: {'ok' if rc == 0 else f'FAILED (exit {rc})'} "
              f"in {time.perf_counter() - t0:.1f} s", flush=True)
        if rc:
            failed.append(name)
    if failed:
        print(f"\nfailed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
