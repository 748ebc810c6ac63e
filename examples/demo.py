"""`make demo`: the main job on the DEM that ships with terrainnav.

Builds the paper-style 64 x 64 map of data/jacksboro.tif (slope costs, 4-connected,
heights normalised to [0, 10], the paper's `gate` visibility when available) and
prints its summary.  Exactly what these two commands do:

    terrainnav build-graph data/jacksboro.tif --size 64 -o out/jacksboro64.npz
    terrainnav info out/jacksboro64.npz
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEM = ROOT / "data" / "jacksboro.tif"
OUT = ROOT / "out"
MAP = OUT / "jacksboro64.npz"


def run(*args):
    """Run one terrainnav command in this process, as the shell would."""
    from terrainnav.cli.main import cli

    print(f"$ terrainnav {' '.join(str(a) for a in args)}", flush=True)
    try:
        cli.main([str(a) for a in args], prog_name="terrainnav", standalone_mode=False)
    except Exception as err:  # noqa: BLE001 - report and stop like the shell would
        print(f"demo: terrainnav {args[0]} failed: {err}", file=sys.stderr)
        raise SystemExit(1) from err
    print(flush=True)


def main():
    from terrainnav.cli.build_graph import visibility_available

    OUT.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    vis = [] if visibility_available() else ["--visibility", "none"]
    run("build-graph", DEM.relative_to(ROOT), "--size", 64, "-o", MAP.relative_to(ROOT), "--no-progress", *vis)
    run("info", MAP.relative_to(ROOT))
    print(f"demo finished in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    import os

    os.chdir(ROOT)
    main()
