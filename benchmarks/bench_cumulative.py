"""Total viewshed (``terrainnav.coverage.cell_counts``) against WhiteboxTools' VisibilityIndex, at equal observer density.

    python benchmarks/bench_cumulative.py [--sizes 64,256] [--factor 1] [--accuracy-factor 4] [--quick]

``--sizes`` takes 64, 128 and 256; ``--quick`` is 64x64 with the accuracy
check at resolution factor 2.

The tool is ``whitebox_workflows`` (``pip install whitebox-workflows``: the
wheel carries the compiled WhiteboxTools runtime, so nothing is downloaded at
first use; it is not a terrainnav dependency).  Without it this prints a line
and exits 0.

Both run in this one process on the Jacksboro DEM (square cells, the
geometric mean of its cell size, so that a range in cells is the same circle
for both), with the same number of threads, an observer 20 m above the ground
and targets on the ground (Whitebox has no target height):

* 64x64 and 128x128, unlimited range; 256x256, range 32 cells (Whitebox's
  ``max_dist``, in map units).  64x64 is always timed and checked at
  resolution factor 1, the others as ``--factor`` and ``--accuracy-factor`` say.
* Timing: ours counts, for every cell, the cells it sees; Whitebox, at
  resolution factor 1, runs one viewshed from every cell ("station") and counts,
  for every cell, the stations that see it.  Both decide the same all-pairs
  relation.  Ours is also timed with the heights swapped (observer 0 m, target
  20 m): a sight line is the same segment either way, so those counts are,
  for every cell, the cells that see it from 20 m up, Whitebox's quantity.  ``--factor F``
  times Whitebox on every F-th row and column only and scales its times by
  the ratio of cells to stations (said so in the output).
* Accuracy: Whitebox's index times its number of stations (rows and columns
  ``% F == 0``) against our exact viewsheds from the same stations, summed
  cell by cell.  Whitebox never counts a station's own cell or its 8
  neighbours and counts the cells on a station's diagonals twice (once per
  octant); ours counts the first always and the second once.  The difference
  is given as is and with Whitebox's conventions applied to our viewsheds, which
  leaves its approximation (a cell's horizon interpolated from the two cells
  nearer the station) alone.  A first line checks those conventions on flat
  grids, where every cell sees every other and its output is conventions only.
* At a range, Whitebox is also timed at resolution factor 8 with and without
  ``max_dist``, to show what the range saves it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_total import load, timed  # noqa: E402
from bench_visibility import jacksboro  # noqa: E402

from terrainnav.coverage import cell_counts  # noqa: E402
from terrainnav.terrain import Terrain  # noqa: E402
from terrainnav.visibility import VisibilityModel, viewshed  # noqa: E402

OBSERVER_HEIGHT = 20.0
#: Range (cells) of each size's case; None is unlimited.
RANGES = {64: None, 128: None, 256: 32}


def import_whitebox():
    try:
        import whitebox_workflows
    except ImportError:
        return None
    return whitebox_workflows


class Whitebox:
    """``visibility_index`` on a DEM written once to a GeoTIFF with square cells."""

    def __init__(self, wb, z, cell, threads, workdir):
        import rasterio
        from rasterio.transform import from_origin

        self.env = wb.WbEnvironment()
        self.env.max_procs = threads
        self.cell = cell
        H, W = z.shape
        path = str(Path(workdir) / f"dem{H}x{W}.tif")
        with rasterio.open(path, "w", driver="GTiff", width=W, height=H, count=1, dtype="float64",
                           transform=from_origin(0.0, H * cell, cell, cell), nodata=-32768.0) as ds:
            ds.write(z, 1)
        self.dem = self.env.read_raster(path)

    def index(self, factor, max_range):
        dist = None if max_range is None else max_range * self.cell
        return self.env.visibility_index(self.dem, station_height=OBSERVER_HEIGHT, resolution_factor=factor,
                                         max_dist=dist)


def stations(shape, factor):
    """Whitebox's stations at a resolution factor: every ``factor``-th row and column from 0."""
    H, W = shape
    return [(r, c) for r in range(0, H, factor) for c in range(0, W, factor)]


def summed_viewsheds(z, obs, max_range):
    """Our exact viewsheds from ``obs`` summed cell by cell: plainly, and under Whitebox's conventions."""
    H, W = z.shape
    plain = np.zeros((H, W), dtype=np.int64)
    conv = np.zeros((H, W), dtype=np.int64)
    dr, dc = np.meshgrid(np.arange(-(H - 1), H), np.arange(-(W - 1), W), indexing="ij")
    weight = np.where(np.abs(dr) == np.abs(dc), 2, 1)
    weight[np.maximum(np.abs(dr), np.abs(dc)) <= 1] = 0
    for r, c in obs:
        v = viewshed(z, r, c, observer_height=OBSERVER_HEIGHT, target_height=0.0, max_range=max_range)
        plain += v
        conv += v * weight[H - 1 - r:2 * H - 1 - r, W - 1 - c:2 * W - 1 - c]
    return plain, conv


def conventions(wb, threads, workdir):
    """On flat grids (every cell visible from everywhere) Whitebox's output is its conventions alone."""
    worst, cases = 0.0, ((7, 9, 1, None), (12, 10, 3, None), (21, 21, 1, 6), (80, 80, 4, 32))
    for H, W, factor, rng in cases:
        z = np.zeros((H, W))
        obs = stations(z.shape, factor)
        got = np.asarray(Whitebox(wb, z, 100.0, threads, workdir).index(factor, rng).to_numpy(dtype="float64"))
        _, conv = summed_viewsheds(z, obs, rng)
        worst = max(worst, float(np.abs(got * len(obs) - conv).max()))
    names = ", ".join(f"{H}x{W} factor {f} range {r or 'unlimited'}" for H, W, f, r in cases)
    print(f"flat grids ({names}): Whitebox's counts minus our viewsheds under its conventions, "
          f"max |diff| {worst:.2g} stations")


def versus(wbt, size, factor=1, accuracy_factor=1, repeat=3):
    z, cs = jacksboro(size)
    cell = float(np.sqrt(cs[0] * cs[1]))
    H, W = z.shape
    rng = RANGES.get(size)
    t = Terrain.from_array(z, cell_size=(cell, cell))
    fwd = VisibilityModel("los", observer_height=OBSERVER_HEIGHT, target_height=0.0, max_range=rng)
    back = VisibilityModel("los", observer_height=0.0, target_height=OBSERVER_HEIGHT, max_range=rng)
    counts, swapped = cell_counts(t, fwd), cell_counts(t, back)
    n_st = len(stations(z.shape, factor))
    runs = {"ours": lambda: cell_counts(t, fwd), "ours swapped": lambda: cell_counts(t, back),
            "whitebox": lambda: wbt.index(factor, rng)}
    best = {k: (float("inf"),) * 2 for k in runs}
    for _ in range(repeat):
        for name, fn in runs.items():
            (w, c), _ = timed(fn, 1)
            best[name] = (min(best[name][0], w), min(best[name][1], c))
    scale = H * W / n_st
    (w, c), (sw, sc), (gw, gc) = best["ours"], best["ours swapped"], best["whitebox"]
    gw, gc = gw * scale, gc * scale
    est = f" (resolution factor {factor}: {n_st} stations, times scaled by {scale:.0f})" if factor > 1 else \
        f" (resolution factor 1: all {n_st} cells stations)"
    print(f"{size}x{size}, cell {cell:.1f} m, observer {OBSERVER_HEIGHT:g} m, target 0 m, range "
          f"{rng or 'unlimited'}{'' if rng is None else ' cells'}, every cell an observer: ours {w:.3f} s wall, "
          f"{c:.3f} s cpu (mean {counts.mean():.0f} cells seen); swapped heights {sw:.3f} s wall, {sc:.3f} s cpu; "
          f"Whitebox {gw:.3f} s wall, {gc:.3f} s cpu{est}: Whitebox/ours {gw / w:.2f} wall, {gc / c:.2f} cpu; "
          f"best of {repeat}; {load()}")
    if rng is not None:
        (_, with_r), _ = timed(lambda: wbt.index(8, rng), 2)
        (_, without), _ = timed(lambda: wbt.index(8, None), 2)
        print(f"  Whitebox at resolution factor 8: {with_r:.3f} s cpu with the range, {without:.3f} s cpu without")
    accuracy(wbt, z, rng, accuracy_factor, swapped)


def accuracy(wbt, z, rng, factor, swapped):
    obs = stations(z.shape, factor)
    n = len(obs)
    wb = np.asarray(wbt.index(factor, rng).to_numpy(dtype="float64")) * n
    plain, conv = summed_viewsheds(z, obs, rng)
    print(f"  accuracy at resolution factor {factor} ({n} stations): Whitebox's count of stations seeing a cell "
          f"(index x {n}), mean {wb.mean():.1f}; our exact count from the same stations, mean {plain.mean():.1f}")
    for label, ours in (("as is", plain), ("Whitebox's conventions", conv)):
        d = wb - ours
        ad = np.abs(d)
        print(f"    {label}: mean |diff| {ad.mean():.2f} stations = {ad.mean() / n:.4f} of the index "
              f"({100 * ad.mean() / ours.mean():.1f} % of our mean), bias {d.mean():+.2f}, "
              f"|diff| <= 1 on {100 * (ad <= 1.0 + 1e-9).mean():.1f} % of cells, max {ad.max():.0f}, "
              f"correlation {np.corrcoef(wb.ravel(), ours.ravel())[0, 1]:.4f}")
    if factor == 1:
        print(f"    our counts with the heights swapped equal the plain sum cell for cell: "
              f"{bool(np.array_equal(swapped, plain))} (max |diff| {np.abs(swapped - plain).max()})")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="64,256", help="grid sizes, of 64, 128 and 256")
    p.add_argument("--factor", type=int, default=1, help="Whitebox's resolution factor in the timing above 64x64")
    p.add_argument("--accuracy-factor", type=int, default=4, help="resolution factor of the accuracy check above 64x64")
    p.add_argument("--repeat", type=int, default=2, help="alternations above 64x64 (3 at 64x64)")
    p.add_argument("--quick", action="store_true", help="64x64 only, accuracy at resolution factor 2")
    a = p.parse_args(argv)
    sizes = [64] if a.quick else [int(s) for s in a.sizes.split(",") if s]
    bad = [s for s in sizes if s not in RANGES]
    if bad or not 1 <= a.factor <= 25 or not 1 <= a.accuracy_factor <= 25 or a.repeat < 1:
        p.error(f"sizes of {sorted(RANGES)}, factors 1..25, repeat >= 1")
    wb = import_whitebox()
    if wb is None:
        print("whitebox_workflows is not installed (pip install whitebox-workflows; not a terrainnav "
              "dependency): skipped")
        return
    import numba
    from importlib.metadata import version

    threads = numba.get_num_threads()
    print(f"\n== total viewshed vs WhiteboxTools VisibilityIndex (whitebox-workflows {version('whitebox-workflows')}), "
          f"{threads} threads each ==")
    with tempfile.TemporaryDirectory() as tmp:
        conventions(wb, threads, tmp)
        for size in sizes:
            z, cs = jacksboro(size)
            wbt = Whitebox(wb, z, float(np.sqrt(cs[0] * cs[1])), threads, tmp)
            if size == 64:
                versus(wbt, 64, 1, 2 if a.quick else 1, repeat=3)
            else:
                versus(wbt, size, a.factor, a.accuracy_factor, repeat=a.repeat)


if __name__ == "__main__":
    main()
