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

#: Start of the slope bounds: below any crossing's slope, finite.
_FLOOR = -1e300


@njit(cache=True, inline="always")
def _max(a, b):
    """``max(a, b)`` as a select, which vectorises; a NaN ``b`` leaves ``a``."""
    return b if b > a else a


@njit(cache=True, inline="always")
def _min(a, b):
    return b if b < a else a


@njit(cache=True)
def bin_geometry(xmax, B):
    """Where the lines of each direction bin cross each column, the same for every observer.

    Bin ``b`` (``-B..B-1``, stored at ``b + B``) holds the directions
    ``u in [b/B, (b+1)/B]``.  In column ``k`` its lines cross the column line
    at rows ``y in [k b/B, k (b+1)/B]``: ``ia, fa`` and ``ib, fb`` are the
    integer and fractional parts of the two ends.  Between columns ``k - 1``
    and ``k`` they cross the row lines ``rows[s:e]`` (``s = start[k * 2B + b
    + B]``, ``e`` the next entry) at ``x`` from ``k - 1 + xa`` to ``k - 1 +
    xb``, ``1/x`` being ``ixa`` and ``ixb`` there.
    """
    nb = 2 * B
    ia = np.zeros((xmax + 1, nb), np.int64)
    ib = np.zeros((xmax + 1, nb), np.int64)
    fa = np.zeros((xmax + 1, nb))
    fb = np.zeros((xmax + 1, nb))
    start = np.zeros((xmax + 1) * nb + 1, np.int64)
    n = 0
    for k in range(1, xmax + 1):
        for b in range(-B, B):
            q = (k * b) // B
            ia[k, b + B] = q
            fa[k, b + B] = (k * b - q * B) / B
            q = (k * (b + 1)) // B
            ib[k, b + B] = q
            fb[k, b + B] = (k * (b + 1) - q * B) / B
            # |u| runs from a0/B to a1/B: row lines q with a0 (k-1)/B < q < a1 k/B
            a0 = b if b >= 0 else -(b + 1)
            n += max(0, (-((-(a0 + 1) * k) // B) - 1) - ((a0 * (k - 1)) // B + 1) + 1)
    rows = np.zeros(n, np.int64)
    xa = np.zeros(n)
    xb = np.zeros(n)
    ixa = np.zeros(n)
    ixb = np.zeros(n)
    i = 0
    for k in range(1, xmax + 1):
        for b in range(-B, B):
            start[k * nb + b + B] = i
            a0 = b if b >= 0 else -(b + 1)
            a1 = a0 + 1
            sgn = 1 if b >= 0 else -1
            for q in range((a0 * (k - 1)) // B + 1, -((-a1 * k) // B)):
                x0 = max(float(k - 1), q * B / a1)
                x1 = float(k) if a0 == 0 else min(float(k), q * B / a0)
                rows[i] = sgn * q
                xa[i] = x0 - (k - 1)
                xb[i] = x1 - (k - 1)
                ixa[i] = 1.0 / x0
                ixb[i] = 1.0 / x1
                i += 1
    start[(xmax + 1) * nb] = i
    return ia, fa, ib, fb, start, rows, xa, xb, ixa, ixb


@njit(cache=True, nogil=True)
def _bin_column(hp, rp, cp, n, k, i0, f0, i1, f1, ze, tol, ub, lb, hk, mx, mn):
    """The bin's crossings of column line ``k`` (frame column ``cp``): their bounds added into ``ub, lb``.

    The crossing height runs piecewise linearly from one end of the bin to
    the other, so the two ends and the cells between bound it (a NaN end,
    which touches nodata, is an ignored crossing: ``-inf``).  ``hk``, when
    not empty, receives the new ``ub``.
    """
    last = i1 if f1 > 0.0 else i1 - 1
    inner = last >= i0 + 1
    if inner:
        row = hp[rp + i0 + 1, cp:cp + n]
        for j in range(n):
            mx[j] = row[j]
            mn[j] = row[j]
        for m in range(i0 + 2, last + 1):
            row = hp[rp + m, cp:cp + n]
            for j in range(n):
                c = row[j]
                mx[j] = _max(mx[j], c)
                mn[j] = _min(mn[j], c)
    ra0 = hp[rp + i0, cp:cp + n]
    rb0 = hp[rp + i0 + 1, cp:cp + n]
    ra1 = hp[rp + i1, cp:cp + n]
    rb1 = hp[rp + i1 + 1, cp:cp + n]
    on0 = f0 == 0.0
    on1 = f1 == 0.0
    invk = 1.0 / k
    store = hk.shape[0] > 0
    for j in range(n):
        a = ra0[j]
        z0 = a if on0 else a + f0 * (rb0[j] - a)
        a = ra1[j]
        z1 = a if on1 else a + f1 * (rb1[j] - a)
        z0 = z0 if z0 == z0 else -np.inf
        z1 = z1 if z1 == z1 else -np.inf
        hi = _max(z0, z1)
        lo = _min(z0, z1)
        if inner:
            hi = _max(hi, mx[j])
            lo = _min(lo, mn[j])
        e = ze[j] + tol
        u = _max(ub[j], (hi - e) * invk)
        ub[j] = u
        lb[j] = _max(lb[j], (lo - e) * invk)
        if store:
            hk[j] = u


@njit(cache=True, nogil=True)
def _bin_rows(hp, rp, cp, n, k, s, e_, rows, xa, xb, ixa, ixb, ze, tol, ub):
    """The bin's crossings of row lines between columns ``k - 1`` and ``k``: their slopes' bound added into ``ub``."""
    for q in range(s, e_):
        m = rows[q]
        ra = hp[rp + m, cp - 1:cp - 1 + n]
        rb = hp[rp + m, cp:cp + n]
        x0 = xa[q]
        x1 = xb[q]
        i0 = ixa[q]
        i1 = ixb[q]
        for j in range(n):
            a = ra[j]
            d = rb[j] - a
            e = ze[j] + tol
            ub[j] = _max(_max(ub[j], (a + x0 * d - e) * i0), (a + x1 * d - e) * i1)


@njit(cache=True, nogil=True)
def _refine(hf, base, dr, X, Wp, ze, th, tol, amb, kst, na, done, stats):
    """Exact tests of the run's observers ``amb[:na]`` against their targets ``(dr, X)`` away.

    Observer ``amb[m]`` has every crossing at ``x <= kst[m]`` proven clear.
    The other crossings are visited farthest from the observer first
    (column lines ``x = k`` and row lines ``|y| = k`` merged by distance),
    each computed as :func:`.los.los_target` computes it -- the same
    integers, fraction and ``t``, whatever the frame -- and tested for all
    the observers still in play at once, compacted after each.  Returns how
    many see their target; they are moved to ``amb[:returned]``.
    """
    adr = abs(dr)
    sr = 1 if dr > 0 else -1
    D = max(adr, 1)
    pt = base + dr * Wp + X
    kmax = 0
    for m in range(na):
        kmax = max(kmax, kst[m])
    nvis = 0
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
    while k1 >= 1 or k2 >= 1:
        if k2 < 1 or (k1 >= 1 and k1 * adr >= k2 * X):
            oa = sr * q1 * Wp + k1
            ob = oa + sr * Wp
            rem = rem1
            f = rem1 * inv1
            t = k1 * inv1
            xs = k1 * D
            k1 -= 1
            rem1 -= adr
            if rem1 < 0:
                rem1 += X
                q1 -= 1
        else:
            oa = sr * k2 * Wp + q2
            ob = oa + 1
            rem = rem2
            f = rem2 * inv2
            t = k2 * inv2
            xs = k2 * X
            k2 -= 1
            q2 -= sq
            rem2 -= srem
            if rem2 < 0:
                rem2 += D
                q2 -= 1
        x = xs
        if x <= kmax * D:
            # the observers whose crossings left are all proven clear see their target
            m2 = 0
            kmax = 0
            for m in range(na):
                j = amb[m]
                km = kst[m]
                if x <= km * D:
                    done[nvis] = j
                    nvis += 1
                else:
                    amb[m2] = j
                    kst[m2] = km
                    kmax = max(kmax, km)
                    m2 += 1
            na = m2
            if na == 0:
                break
        pa = base + oa
        m2 = 0
        if rem == 0:
            for m in range(na):
                j = amb[m]
                e = ze[j]
                z = hf[pa + j]
                amb[m2] = j
                kst[m2] = kst[m]
                m2 += not (z > e + t * ((hf[pt + j] + th) - e) + tol)
        else:
            pb = base + ob
            for m in range(na):
                j = amb[m]
                e = ze[j]
                a = hf[pa + j]
                z = a + f * (hf[pb + j] - a)
                amb[m2] = j
                kst[m2] = kst[m]
                m2 += not (z > e + t * ((hf[pt + j] + th) - e) + tol)
        stats[3] += na
        na = m2
        if na == 0:
            break
    for m in range(na):
        done[nvis] = amb[m]
        nvis += 1
    for m in range(nvis):
        amb[m] = done[m]
    return nvis


@njit(cache=True, nogil=True)
def _sweep_row(hp, P, r, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, strict, symmetric, L,
               ze, valid, cnt, code, UB, LB, hist, za, zb, amb, kst, done, acc, stats):
    """The cone of the observers of frame row ``r``, run by run of ``L``; visible pairs added into ``acc``."""
    Hp, Wp = hp.shape
    Wt = Wp - 2 * P
    Ht = Hp - 2 * P
    ia, fa, ib, fb, start, rows, xa, xb, ixa, ixb = geo
    nb = 2 * B
    hf = hp.ravel()
    rp = r + P
    nohist = np.empty(0)
    for c0 in range(0, Wt, L):
        n = min(L, Wt - c0)
        cp = c0 + P
        orow = hp[rp, cp:cp + n]
        nv = 0
        for j in range(n):
            z = orow[j]
            ze[j] = z + oh
            valid[j] = z > -np.inf
            nv += valid[j]
            cnt[j] = 0
        if nv == 0:
            continue
        for bi in range(nb):
            for j in range(n):
                UB[bi, j] = _FLOOR
                LB[bi, j] = -np.inf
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
            store = k % hs == 0
            for b in range(b_lo, b_hi + 1):
                bi = b + B
                # row lines first, so that the column's pass leaves the final bound in the history
                _bin_rows(hp, rp, cp + k, n, k, start[k * nb + bi], start[k * nb + bi + 1], rows, xa, xb, ixa,
                          ixb, ze, tol, UB[bi])
                _bin_column(hp, rp, cp + k, n, k, ia[k, bi], fa[k, bi], ib[k, bi], fb[k, bi], ze, tol, UB[bi],
                            LB[bi], hist[k // hs, bi] if store else nohist, za, zb)
            invX = 1.0 / X
            lim = X - 1 if strict else X
            for dr in range(max(-lim, d_lo), min(lim, d_hi) + 1):
                bi = min(B - 1, (dr * B) // X) + B
                trow = hp[rp + dr, cp + X:cp + X + n]
                ub = UB[bi]
                lb = LB[bi]
                nvis = 0
                nopen = 0
                for j in range(n):
                    z = trow[j]
                    g = (z + th - ze[j]) * invX
                    ok = valid[j] & (z > -np.inf)
                    vis = ok & (g >= ub[j] + margin)
                    op = ok & (not vis) & (g + margin > lb[j])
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
                # the last column each open target still clears (UB only grows)
                for m in range(na):
                    j = amb[m]
                    g = (trow[j] + th - ze[j]) * invX - margin
                    i = k // hs
                    while i > 0 and hist[i, bi, j] > g:
                        i -= 1
                    kst[m] = i * hs
                nv2 = _refine(hf, rp * Wp + cp, dr, X, Wp, ze, th, tol, amb, kst, na, done, stats)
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
def sweep_counts(hp, P, r_lo, r_hi, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, strict,
                 symmetric, L, acc, stats):
    """Visible pairs of one cone for the observers of frame rows ``r_lo..r_hi-1``, added into ``acc[task]``.

    ``hp``: the frame's heights padded by ``P > xmax`` cells of ``-inf`` on
    every side; ``acc`` is flat over the padded frame.  ``B``: direction
    bins per unit of ``u``; ``hs``: the bound history is kept every ``hs``
    columns; ``L``: observers per run.  ``rs2maj, rs2min, range2``: the
    squared range-unit sizes of the frame's major and minor axes and the
    squared range.  ``strict``: the cone leaves out its diagonals (another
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
        UB = np.empty((2 * B, L))
        LB = np.empty((2 * B, L))
        hist = np.full((xmax // hs + 1, 2 * B, L), _FLOOR)
        za = np.empty(L)
        zb = np.empty(L)
        amb = np.empty(L, np.int64)
        kst = np.empty(L, np.int64)
        done = np.empty(L, np.int64)
        for r in range(r_lo + task, r_hi, n_task):
            _sweep_row(hp, P, r, oh, th, tol, margin, B, hs, xmax, geo, rs2maj, rs2min, range2, strict, symmetric, L,
                       ze, valid, cnt, code, UB, LB, hist, za, zb, amb, kst, done, acc[task], stats[task])
