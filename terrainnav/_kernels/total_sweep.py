"""Total viewshed by a horizon-bound sweep: most pairs settled by two bounds, the rest by a short exact test.

The pairs of one observer are split into four cones by the major axis of
their offset (right, left, down, up).  Each cone is swept outwards one
column ``k`` (major-axis distance) at a time, in a frame where it is the
right cone (the heights flipped and/or transposed), for a run of observers
of one grid row at once: every quantity below is a vector over that run,
read from contiguous slices of the heights.

A sight line of the right cone runs in the direction ``u = dr/dc``
(``|u| <= 1``).  A crossing it samples (docs/visibility.md) at major-axis
distance ``x`` has the slope ``g = (z - eye - tol) / x``, and the target
``T = (dr, X)`` is hidden exactly when some crossing has
``g > (z_T + target_height - eye) / X``.  Every crossing of a line to a
target of column ``X`` lies at ``x <= X - 1`` (row lines are crossed at
``x = m X / |dr|``).  The directions are cut into ``2B`` bins of width
``1/B``; for each bin, each observer and each column ``k`` the sweep keeps

- ``UB``: the largest slope any crossing of any line of the bin can have
  at ``x <= k``: on a column line the crossing height is piecewise linear
  between the bin's two ends, so the ends and the cells between bound it;
  on a row line the slope is monotone in ``x``, so the ends of the stretch
  the bin's lines cross bound it;
- ``LB``: the largest over columns ``<= k`` of the least crossing height
  of the bin's lines on that column line: every line of the bin crosses
  every column line, so this is reached by some crossing of every line.

A target whose slope clears ``UB`` of its bin by a margin is visible; one
below ``LB`` by the margin is hidden.  The margin (far below the
tolerance, far above rounding) keeps both proofs true in floating point.
For the others, ``UB`` is kept column by column: the crossings up to the
last column whose ``UB`` the target clears are proven clear, and only the
ones beyond it are tested exactly -- computed as :func:`.los.los_target`
computes them -- so the counts are exactly those of ``viewshed``.

Nodata cells are ``-inf`` in the swept heights: they never raise ``UB``,
make ``LB`` of their bin ``-inf`` for that column, and are never counted as
observers or targets (a crossing that interpolates one is ignored, as in
the exact model).

Work per observer: ``O(B R)`` bin updates per cone for a range of ``R``
cells, ``O(1)`` per target, plus the exact tests of the targets the bounds
leave open, from the last proven column onwards.  Memory per thread: the
bounds of one run, ``O(R B L)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .total_bounds import bin_slab


@njit(cache=True, nogil=True)
def _refine(hf, base, dr, X, Wp, ze, th, tol, kc, d2m, amb, kst, na, co, cw, pos, stats):
    """Exact tests of the run's observers ``amb[:na]`` against their targets ``(dr, X)`` away.

    Observer ``amb[m]`` has every crossing at ``x <= kst[m]`` proven clear.
    The crossings beyond the smallest ``kst`` are listed once for the whole
    run (their geometry is the same for every observer of it), farthest
    from the observer first -- column lines ``x = k`` and row lines
    ``|y| = k`` merged by distance -- each as :func:`.los.los_target`
    computes it: the same integers, fraction, ``t`` and curvature drop
    (``kc``, the target's squared distance ``d2m``), whatever the frame.
    ``pos[k]`` is how many of them lie beyond ``x = k``.  Each observer then
    tests its own ``pos[kst[m]]`` crossings.  Returns how many see their
    target; they are moved to ``amb[:returned]``.
    """
    adr = abs(dr)
    sr = 1 if dr > 0 else -1
    D = max(adr, 1)
    kmin = kst[0]
    for m in range(1, na):
        kmin = min(kmin, kst[m])
    # column line k1 at y = sr (q1 + rem1/X), row line k2 at x = q2 + rem2/|dr|, stepped
    # down from the far end in integers; distances compared as x * D
    k1 = X - 1
    q1 = (k1 * adr) // X
    rem1 = k1 * adr - q1 * X
    k2 = adr - 1
    sq = X // D
    srem = X - sq * D
    q2 = (k2 * X) // D
    rem2 = k2 * X - q2 * D
    inv1 = 1.0 / X
    inv2 = 1.0 / D
    nc = 0
    kc_ = X - 1  # pos[k] for k > kc_ is set
    while k1 >= 1 or k2 >= 1:
        if k2 < 1 or (k1 >= 1 and k1 * adr >= k2 * X):
            x = k1 * D
            if x <= kmin * D:
                break
            oa = sr * q1 * Wp + k1
            ob = oa + sr * Wp if rem1 else oa
            f = rem1 * inv1
            t = k1 * inv1
            k1 -= 1
            rem1 -= adr
            if rem1 < 0:
                rem1 += X
                q1 -= 1
        else:
            x = k2 * X
            if x <= kmin * D:
                break
            oa = sr * k2 * Wp + q2
            ob = oa + 1 if rem2 else oa
            f = rem2 * inv2
            t = k2 * inv2
            k2 -= 1
            q2 -= sq
            rem2 -= srem
            if rem2 < 0:
                rem2 += D
                q2 -= 1
        while x <= kc_ * D:
            pos[kc_] = nc
            kc_ -= 1
        co[0, nc] = base + oa
        co[1, nc] = base + ob
        cw[0, nc] = f
        cw[1, nc] = t
        nc += 1
    while kc_ >= kmin:
        pos[kc_] = nc
        kc_ -= 1
    pt = base + dr * Wp + X
    kd = kc * d2m
    ca = co[0]
    cb = co[1]
    cf = cw[0]
    ct = cw[1]
    nvis = 0
    ntest = 0
    for m in range(na):
        j = amb[m]
        e = ze[j]
        zt = hf[pt + j] + th - kd
        n = pos[kst[m]]
        ntest += n
        blocked = False
        # a crossing on a cell (f = 0) reads that cell twice: a + 0 (a - a) is a, and a nodata
        # cell (-inf) gives NaN, which never blocks either
        for c in range(n):
            a = hf[ca[c] + j]
            t = ct[c]
            z = a + cf[c] * (hf[cb[c] + j] - a)
            z -= kc * t * t * d2m
            blocked |= z > e + t * (zt - e) + tol
        # no branch on the outcome: the next pair's loads need not wait for this one's
        amb[nvis] = j
        nvis += not blocked
    stats[3] += ntest
    return nvis


@njit(cache=True, nogil=True)
def _sweep_row(hp, hb, shift, floor, ninf, P, r, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, kc, cmaj2, cmin2,
               major_first, strict, symmetric, L,
               ze, eb, ep, valid, cnt, code, UB, LB, hist, zz, za, zb, amb, kst, co, cw, pos, acc, stats):
    """The cone of the observers of frame row ``r``, run by run of ``L``; visible pairs added into ``acc``.

    ``hb`` is ``hp - shift`` in the bounds' type (float32 unless the
    heights are near its range): slopes do not change with a shift of every
    height, and the rounding is then that of the relief, not the altitude.
    The bounds ``UB, LB, hist``, ``eb`` and the targets' slopes compared
    with them are of that type too (their rounding, a few units of its
    precision at the relief's scale, is far inside the margin); the exact
    tests are float64, from ``hp``.
    """
    Hp, Wp = hp.shape
    Wt = Wp - 2 * P
    Ht = Hp - 2 * P
    invk = geo[10]  # 1/k in the bounds' type (see total_bounds.frame_geometry)
    bt = hb.dtype.type  # the bounds' type: the targets' slopes and the margin are compared in it
    mb = bt(margin)
    nb = 2 * B
    hf = hp.ravel()
    rp = r + P
    for c0 in range(0, Wt, L):
        n = min(L, Wt - c0)
        cp = c0 + P
        orow = hp[rp, cp:cp + n]
        nv = 0
        for j in range(n):
            z = orow[j]
            ze[j] = z + oh
            eb[j] = z + oh + tol - shift
            ep[j] = z + oh - shift
            valid[j] = z > -np.inf
            nv += valid[j]
            cnt[j] = 0
        if nv == 0:
            continue
        for bi in range(nb):
            for j in range(n):
                UB[bi, j] = floor
                LB[bi, j] = ninf
        # the first column's neighbours: always visible
        for dr in range(-1, 2):
            if strict and dr != 0:
                continue
            trow = hp[rp + dr, cp + 1:cp + 1 + n]
            for j in range(n):
                v = valid[j] & (trow[j] > -np.inf)
                cnt[j] += v
                if symmetric:
                    acc[(rp + dr) * Wp + cp + 1 + j] += v
        # the run's first observer has the most targets in the grid
        for k in range(1, min(xmax, Wt - 1 - c0)):
            X = k + 1
            if X * X * rs2maj > range2:
                break
            # the rows of column X's targets in range and in the grid, and their
            # bins (a bin left without targets never holds one again)
            drmax = X
            while drmax > 0 and drmax * drmax * rs2min + X * X * rs2maj > range2:
                drmax -= 1
            d_lo = max(-drmax, -r)
            d_hi = min(drmax, Ht - 1 - r)
            b_lo = (d_lo * B) // X
            b_hi = min(B - 1, (d_hi * B) // X)
            bin_slab(hb, rp, cp + k, n, k, b_lo, b_hi, B, geo, eb, ninf, UB, LB, hist, k // hs, k % hs == 0, zz, za, zb)
            invX = invk[X]
            lim = X - 1 if strict else X
            for dr in range(max(-lim, d_lo), min(lim, d_hi) + 1):
                bi = min(B - 1, (dr * B) // X) + B
                trow = hb[rp + dr, cp + X:cp + X + n]
                d2m = X * X * cmaj2 + dr * dr * cmin2 if major_first else dr * dr * cmin2 + X * X * cmaj2
                kd = kc * d2m
                tkb = bt(th - kd)
                ub = UB[bi]
                lb = LB[bi]
                nvis = 0
                nopen = 0
                for j in range(n):
                    z = trow[j]
                    g = (z + tkb - ep[j]) * invX
                    ok = valid[j] & (z > ninf)
                    vis = ok & (g >= ub[j] + mb)
                    op = ok & (not vis) & (not (g + mb <= lb[j]))  # NaN (overflow): open
                    cnt[j] += vis
                    code[j] = vis + 2 * op
                    nvis += vis
                    nopen += op
                if symmetric and nvis > 0:
                    base1 = (rp + dr) * Wp + cp + X
                    for j in range(n):
                        acc[base1 + j] += code[j] & 1
                na = 0
                if nopen > 0:
                    for j in range(n):
                        amb[na] = j
                        na += code[j] >> 1
                stats[0] += nvis
                stats[1] += na
                if na == 0:
                    continue
                # the last column each open target still clears (UB only grows): the two
                # latest kept bounds are read for every target with no branch between (their
                # loads overlap), the few that clear neither search on
                i0 = k // hs
                i1 = max(i0 - 1, 0)
                h0 = hist[i0, bi]
                h1 = hist[i1, bi]
                deep = 0
                for m in range(na):
                    j = amb[m]
                    g = (trow[j] + tkb - ep[j]) * invX - mb
                    s1 = h0[j] > g
                    s2 = s1 & (h1[j] > g)
                    i = max(i0 - s1 - s2, 0) if g == g else 0
                    kst[m] = i
                    deep += s2 & (i > 0)
                if deep > 0:
                    for m in range(na):
                        i = kst[m]
                        if i == i1 - 1 and i > 0:
                            j = amb[m]
                            g = (trow[j] + tkb - ep[j]) * invX - mb
                            while i > 0 and hist[i, bi, j] > g:
                                i -= 1
                            kst[m] = i
                for m in range(na):
                    kst[m] *= hs
                nv2 = _refine(hf, rp * Wp + cp, dr, X, Wp, ze, th, tol, kc, d2m, amb, kst, na, co, cw, pos, stats)
                stats[2] += nv2
                base1 = (rp + dr) * Wp + cp + X
                for m in range(nv2):
                    j = amb[m]
                    cnt[j] += 1
                    if symmetric:
                        acc[base1 + j] += 1
        for j in range(n):
            acc[rp * Wp + cp + j] += cnt[j]


@njit(cache=True, parallel=True)
def sweep_counts(hp, hb, shift, floor, ninf, P, r_lo, r_hi, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, kc, cmaj2,
                 cmin2, major_first, strict, symmetric, L, acc, stats):
    """Visible pairs of one cone for the observers of frame rows ``r_lo..r_hi-1``, added into ``acc[task]``.

    ``hp``: the frame's heights padded by ``P > xmax`` cells of ``-inf`` on
    every side; ``acc`` is flat over the padded frame.  ``B``: direction
    bins per unit of ``u``; ``hs``: the bound history is kept every ``hs``
    columns; ``L``: observers per run.  ``rs2maj, rs2min, range2``: the
    squared range-unit sizes of the frame's major and minor axes and the
    squared range.  ``kc``: the curvature coefficient, ``cmaj2, cmin2``:
    the squared metre cell sizes of the major and minor axes, and
    ``major_first``: the major axis is the original rows (so the squared
    distance sums its term first, as :func:`.los.los_target` does).  ``strict``: the cone leaves out its diagonals (another
    cone holds them); ``symmetric``: a visible pair also counts for its
    target.  ``stats[task]`` adds: pairs proven visible, pairs tested
    exactly, of them visible, crossing tests.  Task ``t`` takes every
    ``T``-th row and adds into ``acc[t]`` only.
    """
    n_task = acc.shape[0]
    for task in prange(n_task):
        ze = np.empty(L)
        valid = np.empty(L, np.bool_)
        cnt = np.empty(L, np.int32)
        code = np.empty(L, np.uint8)
        dt = hb.dtype
        eb = np.empty(L, dt)
        ep = np.empty(L, dt)
        UB = np.empty((2 * B, L), dt)
        LB = np.empty((2 * B, L), dt)
        hist = np.empty((xmax // hs + 1, 2 * B, L), dt)
        hist[0] = floor  # column 0: no crossing yet; the others are written before they are read
        zz = np.empty((2, L), dt)
        za = np.empty(L, dt)
        zb = np.empty(L, dt)
        amb = np.empty(L, np.int64)
        kst = np.empty(L, np.int64)
        co = np.empty((2, 2 * xmax + 2), np.int64)
        cw = np.empty((2, 2 * xmax + 2))
        pos = np.empty(xmax + 1, np.int64)
        for r in range(r_lo + task, r_hi, n_task):
            _sweep_row(hp, hb, shift, floor, ninf, P, r, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, kc, cmaj2, cmin2,
                       major_first, strict, symmetric, L,
                       ze, eb, ep, valid, cnt, code, UB, LB, hist, zz, za, zb, amb, kst, co, cw, pos, acc[task], stats[task])
