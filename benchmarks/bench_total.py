"""Total viewshed (``terrainnav.coverage``) against GDAL's per-observer loop, and its speed ladder.

Run as ``bench_visibility.py --only total`` (or this file directly, same
options: ``--ladder 128,256,512`` and ``--range-ladder``).  Every ratio is
measured in this one process; wall and process CPU time (all threads) are
both printed, with the load average, since the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_visibility import GdalViewshed, import_gdal, jacksboro, observers  # noqa: E402

from terrainnav.coverage import cell_counts  # noqa: E402
from terrainnav.terrain import Terrain  # noqa: E402
from terrainnav.visibility import VisibilityModel  # noqa: E402


def timed(fn, repeat=3):
    """Best wall and best cpu time of ``repeat`` runs (each on its own), and the last result."""
    best, out = (float("inf"), float("inf")), None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        best = (min(best[0], time.perf_counter() - t0), min(best[1], time.process_time() - c0))
    return best, out


def load():
    return "load average " + ", ".join(f"{x:.1f}" for x in os.getloadavg())


def versus_gdal(gdal, size, oh, th, max_range=None, sample=None, repeat=7):
    """Our counts vs GDAL's loop over every cell (or ``sample`` observers, extrapolated).

    The two alternate, ``repeat`` times each; best wall and best cpu of each.
    """
    z, cs = jacksboro(size)
    t = Terrain.from_array(z, cell_size=cs)
    m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=max_range)
    counts = cell_counts(t, m)
    ours = lambda: cell_counts(t, m)  # noqa: E731
    line = f"{size}x{size}, observer {oh:g} m, target {th:g} m, range {max_range or 'unlimited'}: "
    if gdal is None:
        (w, c), _ = timed(ours, repeat)
        print(line + f"ours {w:.3f} s wall, {c:.3f} s cpu (mean {counts.mean():.0f} cells seen); GDAL absent")
        return
    gv = GdalViewshed(gdal, z)
    dist = 0.0 if max_range is None else float(max_range)
    H, W = z.shape
    obs = [(r, q) for r in range(H) for q in range(W)] if sample is None else observers(z, sample, seed=2)

    def loop():
        s = 0
        for r, q in obs:
            out = gdal.ViewshedGenerate(gv.band, "MEM", "", [], q + 0.5, -(r + 0.5), oh, th, 255, 0, 0, -1, 0.0,
                                        gdal.GVM_Edge, dist)
            s += out.GetRasterBand(1).Checksum()
        return s

    best = {"ours": (float("inf"),) * 2, "gdal": (float("inf"),) * 2}
    for _ in range(repeat):
        for name, fn in (("ours", ours), ("gdal", loop)):
            (w, c), _ = timed(fn, 1)
            best[name] = (min(best[name][0], w), min(best[name][1], c))
    (w, c), (gw, gc) = best["ours"], best["gdal"]
    scale = H * W / len(obs)
    gw, gc = gw * scale, gc * scale
    est = " (extrapolated from %d observers)" % len(obs) if sample else ""
    print(line + f"ours {w:.3f} s wall, {c:.3f} s cpu (mean {counts.mean():.0f} cells seen); GDAL loop {gw:.3f} s "
          f"wall, {gc:.3f} s cpu{est}: GDAL/ours {gw / w:.2f} wall, {gc / c:.2f} cpu; best of {repeat}; {load()}")


def ladder(sizes, max_range, oh=20.0, th=0.0, method="auto"):
    print(f"-- ladder, range {max_range} cells, observer {oh:g} m, target {th:g} m, method {method}")
    prev = None
    for size in sizes:
        z, cs = jacksboro(size)
        t = Terrain.from_array(z, cell_size=cs)
        m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=max_range)
        if prev is None:  # compile and load the kernels first, on a corner
            cell_counts(Terrain.from_array(z[:64, :64].copy(), cell_size=cs), m, method=method)
        st = {}
        (w, c), counts = timed(lambda: cell_counts(t, m, method=method, stats=st), 1)
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
        grow = "" if prev is None else (f", growth exponent (in cells) {np.log(c / prev[1]) / np.log(size**2 / prev[0]):.2f}"
                                        f" cpu")
        print(f"{size}x{size}: {w:.2f} s wall, {c:.2f} s cpu, mean {counts.mean():.0f} cells seen, "
              f"peak RSS {peak:.0f} MiB{grow}{_settled(st, counts, oh == th)}; {load()}", flush=True)
        prev = (size**2, c)


def _settled(st, counts, symmetric):
    """How the bounds settled the pairs (empty for the offsets method)."""
    if not st:
        return ""
    visible = (counts.sum() - np.count_nonzero(counts)) // (2 if symmetric else 1)
    return (f", visible pairs proven by the bounds {st['proven_visible'] / max(1, visible):.1%}, pairs tested "
            f"exactly {st['tested']:.3g} ({st['crossing_tests'] / max(1, st['tested']):.1f} crossings each)")


def methods(size, crop, max_range, oh=20.0, th=0.0, repeat=2):
    """The bounds against the offsets, alternating in this process, on a ``crop`` of the ``size`` grid."""
    z, cs = jacksboro(size)
    z = z[:crop, :crop].copy()
    t = Terrain.from_array(z, cell_size=cs)
    m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=max_range)
    best = {}
    for _ in range(repeat):
        for name in ("offsets", "bounds"):
            (w, c), counts = timed(lambda: cell_counts(t, m, method=name), 1)
            prev = best.get(name, (float("inf"),) * 2)
            best[name] = (min(prev[0], w), min(prev[1], c))
            if name == "offsets":
                want = counts
            assert np.array_equal(counts, want)
    (ow, oc), (bw, bc) = best["offsets"], best["bounds"]
    print(f"{crop}x{crop} crop of {size}x{size}, range {max_range}, observer {oh:g} m, target {th:g} m: offsets "
          f"{ow:.2f} s wall, {oc:.2f} s cpu; bounds {bw:.2f} s wall, {bc:.2f} s cpu: offsets/bounds {ow / bw:.2f} "
          f"wall, {oc / bc:.2f} cpu (counts equal); best of {repeat}; {load()}", flush=True)


def range_ladder(size, ranges, oh=20.0, th=0.0):
    print(f"-- range ladder on {size}x{size}, observer {oh:g} m, target {th:g} m")
    z, cs = jacksboro(size)
    t = Terrain.from_array(z, cell_size=cs)
    prev = None
    for rng in ranges:
        m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=rng)
        cell_counts(t, m)
        (w, c), counts = timed(lambda: cell_counts(t, m), 1)
        grow = "" if prev is None else f", growth exponent (in range) {np.log(c / prev[1]) / np.log(rng / prev[0]):.2f} cpu"
        print(f"range {rng}: {w:.2f} s wall, {c:.2f} s cpu, mean {counts.mean():.0f} cells seen{grow}; {load()}")
        prev = (rng, c)


def section_total(gdal, sizes=(128, 256, 512), ranges=(12, 25, 50), ladder_range=25, versus=True, method="auto",
                  compare=(), ladder_th=0.0):
    import numba

    print(f"\n== total viewshed (terrainnav.coverage.cell_counts), {numba.get_num_threads()} threads ==")
    if versus:
        for oh, th in ((20.0, 0.0), (20.0, 20.0)):
            versus_gdal(gdal, 64, oh, th)
        versus_gdal(gdal, 256, 20.0, 0.0, max_range=32, sample=2048, repeat=2)
    for crop in compare:
        methods(1024, crop, 100)
    if sizes:
        ladder(sizes, ladder_range, th=ladder_th, method=method)
    if ranges:
        range_ladder(256, ranges)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ladder", default="128,256,512", help="sizes of the ladder ('' to skip)")
    p.add_argument("--ladder-range", type=int, default=25, help="range (cells) of the size ladder")
    p.add_argument("--ladder-target-height", type=float, default=0.0,
                   help="target height of the size ladder (20 = the observer's: the symmetric case)")
    p.add_argument("--range-ladder", default="12,25,50", help="ranges on 256x256 ('' to skip)")
    p.add_argument("--no-gdal", action="store_true", help="skip the comparisons with GDAL's loop")
    p.add_argument("--method", default="auto", choices=("auto", "bounds", "offsets"), help="method of the ladder")
    p.add_argument("--compare", default="", help="crops of the 1024x1024 grid (range 100) on which the bounds and "
                   "the offsets alternate, e.g. 192,256 ('' to skip)")
    a = p.parse_args(argv)
    section_total(import_gdal(), [int(s) for s in a.ladder.split(",") if s],
                  [int(s) for s in a.range_ladder.split(",") if s], a.ladder_range, not a.no_gdal, a.method,
                  [int(s) for s in a.compare.split(",") if s], a.ladder_target_height)


if __name__ == "__main__":
    main()
