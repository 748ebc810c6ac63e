"""The total viewshed by the horizon-bound sweep (:mod:`terrainnav._kernels.total_sweep`).

The four cones of every observer's pairs are swept in four frames of the
heights -- as they are, columns flipped, transposed, rows flipped then
transposed -- each padded with ``-inf`` so that no read leaves the array.
With equal observer and target heights a visible pair counts for both its
cells, and only two cones are swept.  The counts are sums of integers, so
they never depend on the threads.
"""

from __future__ import annotations

import math

import numpy as np

from ._kernels.total_bounds import FLOOR32, FLOOR64
from ._validation import check_memory
from .coverage import (_BINS_PER_CELL, _BINS_PER_CELL_UNLIMITED, _F32_MAX_SCALE, _HIST_STEP, _MARGIN, _MARGIN_F32,
                       _RUN, TASKS, _bar, range_limits)
from .visibility.options import TOLERANCE

#: Cones: frame, whether it leaves out the diagonals, and the major axis (0 rows, 1 columns).
_CONES = ((0, False, 1), (1, False, 1), (2, True, 0), (3, True, 0))


def _frame(h, f):
    return (h, h[:, ::-1], h.T, h[::-1, :].T)[f]


def _unframe(a, f):
    return (a, a[:, ::-1], a.T, a.T[::-1, :])[f]


def sweep_cell_counts(s, progress, memory_limit, stats=None):
    """Flat int64 counts (observer's own cell included) of the ``los`` model set up in ``s``."""
    from ._kernels.total_bounds import bin_geometry, frame_geometry
    from ._kernels.total_sweep import sweep_counts

    m = s.model
    oh, th = float(m.observer_height), float(m.target_height)
    symmetric = oh == th
    H, W = s.H, s.W
    cones = [c for c in _CONES if not (symmetric and c[0] in (1, 3))]
    # the tolerance is TOLERANCE * max(1, largest |height|)
    scale = s.tol / TOLERANCE + abs(oh) + abs(th)
    plan = []
    for f, strict, major in cones:
        Ht, Wt = (H, W) if major == 1 else (W, H)
        xmax = min(Wt - 1, s.half[major] if math.isfinite(s.range2) else Wt - 1)
        if xmax >= 1:
            plan.append((f, strict, major, Ht, Wt, xmax))
    if not plan:
        return np.isfinite(s.h).ravel().astype(np.int64)
    big = max(p[5] for p in plan)
    B = max(1, int(round(big * (_BINS_PER_CELL if range_limits(s) else _BINS_PER_CELL_UNLIMITED))))
    # float32 bounds (half the memory traffic) unless the heights come near its range, on heights
    # shifted to the middle of the relief, and the targets' slopes compared with them in float32 on
    # the same heights.  Their rounding is a few units of 2**-24 of the largest number in them
    # (shifted height, eye height, curvature drop as a slope), which the margin clears; the float64
    # margin, which scales with the altitude, is kept on top.
    f32 = scale < _F32_MAX_SCALE
    dtype = np.float32 if f32 else np.float64
    shift, margin = 0.0, _MARGIN * scale
    if f32:
        z = s.h[np.isfinite(s.h)]
        lo, hi = (float(z.min()), float(z.max())) if z.size else (0.0, 0.0)
        shift = (lo + hi) / 2
        drop = 2 * s.kc * big * (s.cs2[0] + s.cs2[1])
        margin += _MARGIN_F32 * (max(1.0, (hi - lo) / 2) + abs(oh) + abs(th) + s.tol + drop)
    # the bounds' start (below any slope, finite) and -inf, in their type
    floor, ninf = dtype(FLOOR32 if f32 else FLOOR64), dtype(-np.inf)
    hs = _HIST_STEP
    size = np.dtype(dtype).itemsize
    # long runs share each bin's setup among more observers (the 1024² grid at range 100: 96 s wall
    # with runs of 256, 85 s with 512 or 1024, 80 s with 1024 and the history every 8 columns);
    # their bounds are kept under 64 MB a task
    run = max(64, min(_RUN, max(H, W), (64 << 20) // (size * 2 * B * (big // hs + 3))))
    per_task = size * run * 2 * B * (big // hs + 3) + 8 * run * 16 + 80 * big
    # the bins' geometry: four numbers per column and bin, five per row-line stretch (at most 2k + 2B in column k)
    geometry = 32 * (big + 1) * 2 * B + 40 * (big + 1) * (big + 2 * B)
    P = big + 1
    padded = (H + 2 * P) * (W + 2 * P)
    check_memory(TASKS * padded * 4 + (8 + size * f32) * padded + 2 * per_task + geometry + 16 * H * W,
                 f"a total viewshed of {H}x{W} cells (sweep, {TASKS} count rows)", limit=memory_limit)
    geo = bin_geometry(big, B)
    # a row of 128 bytes per task: tasks on different cores never write one cache line
    st = np.zeros((TASKS, 16), np.int64)
    total = np.zeros((H, W), np.int64)
    rows = sum(p[3] for p in plan)
    bar = _bar(rows, "total viewshed (los, bounds)", progress)
    # a call per progress step: every task takes a few rows of it
    step = max(4 * TASKS, -(-rows // 32))
    try:
        for f, strict, major, Ht, Wt, xmax in plan:
            a = _frame(s.h, f)
            hp = np.full((Ht + 2 * P, Wt + 2 * P), -np.inf)
            hp[P:P + Ht, P:P + Wt] = np.where(np.isfinite(a), a, -np.inf)
            rs2maj, rs2min = (s.rs2[1], s.rs2[0]) if major == 1 else (s.rs2[0], s.rs2[1])
            cmaj2, cmin2 = (s.cs2[1], s.cs2[0]) if major == 1 else (s.cs2[0], s.cs2[1])
            hb = (hp - shift).astype(dtype) if f32 else hp
            fgeo = frame_geometry(geo, B, s.kc, cmaj2, cmin2, dtype)
            acc = np.zeros((TASKS, hp.size), np.int32)
            for r0 in range(0, Ht, step):
                r1 = min(Ht, r0 + step)
                sweep_counts(hp, hb, shift, floor, ninf, P, r0, r1, oh, th, s.tol, margin, B, hs, xmax, fgeo, rs2maj, rs2min, s.range2,
                             s.kc, cmaj2, cmin2, major == 0, strict, symmetric, run, acc, st)
                if bar is not None:
                    bar.update(r1 - r0)
            c = acc.sum(axis=0, dtype=np.int64).reshape(hp.shape)[P:P + Ht, P:P + Wt]
            total += _unframe(c, f)
            del acc, hp, hb
    finally:
        if bar is not None:
            bar.close()
    if stats is not None:
        tot = st.sum(axis=0)
        stats.update(proven_visible=int(tot[0]), tested=int(tot[1]), tested_visible=int(tot[2]),
                     crossing_tests=int(tot[3]), bounds_type=np.dtype(dtype).name)
    return (total + np.isfinite(s.h)).ravel()
