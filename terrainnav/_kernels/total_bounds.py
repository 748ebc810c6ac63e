"""Slope bounds of the horizon-bound sweep (:mod:`.total_sweep`): direction bins, column by column.

Bin ``b`` of a cone holds the sight-line directions ``u = dr/dc`` in
``[b/B, (b+1)/B]``.  For a run of observers, the functions here add to the
bin's bounds the crossings its lines make in one column slab: ``ub`` is
never below the slope ``(z - eye - tol) / x`` of any of them, ``lb`` never
above the least crossing slope of any one line on the column line (which
every line of the bin crosses).  With curvature each bound is lowered by
the least (``ub``) or the most (``lb``) drop any line of the bin gets there.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Start of the slope bounds, float64 and float32: below any crossing's slope, finite.
FLOOR64 = -1e300
FLOOR32 = -3e38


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
def _end(hb, r, cp, n, f, ninf, out):
    """The crossing heights of a bin's end on a column line: rows ``r`` and ``r + 1`` at fraction ``f``.

    A NaN (the end touches nodata) is an ignored crossing: ``-inf``.
    """
    ra = hb[r, cp:cp + n]
    if f == 0.0:
        for j in range(n):
            out[j] = ra[j]
        return
    rb = hb[r + 1, cp:cp + n]
    for j in range(n):
        a = ra[j]
        z = a + f * (rb[j] - a)
        out[j] = z if z == z else ninf


@njit(cache=True, nogil=True)
def bin_slab(hb, rp, cp, n, k, b_lo, b_hi, B, geo, eb, ninf, UB, LB, hist, hi, store, zz, mx, mn):
    """The crossings of bins ``b_lo..b_hi`` between columns ``k - 1`` and ``k`` (frame column ``cp``), added to their bounds.

    For each bin, first the row lines it crosses in the slab (on a row line
    the slope is monotone in ``x``, so the two ends of the stretch bound
    it), then column line ``k``: there the crossing height runs piecewise
    linearly from one end of the bin to the other, so the two ends and the
    cells between bound it.  A bin's upper end is the next bin's lower end,
    so each end is interpolated once (``zz`` holds the last two).  ``eb``:
    the observers' eye heights plus the tolerance; the curvature drops
    (``geo``, from :func:`frame_geometry`) lower ``UB`` by the least and
    ``LB`` by the most drop of the bin's crossings.  When ``store``,
    ``hist[hi]`` receives the new ``UB``.  Every number is of the bounds'
    type (``hb``'s), so that a float32 sweep stays float32 throughout;
    ``ninf`` is ``-inf`` in it.
    """
    ia, fa, ib, fb, start, rows, xa, xb, ixa, ixb, invk, dhi, dlo, rdrop = geo
    nb = 2 * B
    if b_lo > b_hi:
        return
    invk_ = invk[k]
    cur = 0
    _end(hb, rp + ia[k, b_lo + B], cp, n, fa[k, b_lo + B], ninf, zz[0])
    for b in range(b_lo, b_hi + 1):
        bi = b + B
        ub = UB[bi]
        lb = LB[bi]
        for q in range(start[k * nb + bi], start[k * nb + bi + 1]):
            m = rows[q]
            ra = hb[rp + m, cp - 1:cp - 1 + n]
            rb = hb[rp + m, cp:cp + n]
            x0 = xa[q]
            x1 = xb[q]
            i0 = ixa[q]
            i1 = ixb[q]
            drop = rdrop[q]
            for j in range(n):
                a = ra[j]
                d = rb[j] - a
                e = eb[j]
                ub[j] = _max(_max(ub[j], (a + x0 * d - e) * i0 - drop), (a + x1 * d - e) * i1 - drop)
        i0 = ia[k, bi]
        i1 = ib[k, bi]
        _end(hb, rp + i1, cp, n, fb[k, bi], ninf, zz[1 - cur])
        z0 = zz[cur]
        z1 = zz[1 - cur]
        cur = 1 - cur
        last = i1 if fb[k, bi] > 0.0 else i1 - 1
        inner = last >= i0 + 1
        if inner:
            row = hb[rp + i0 + 1, cp:cp + n]
            for j in range(n):
                mx[j] = row[j]
                mn[j] = row[j]
            for m in range(i0 + 2, last + 1):
                row = hb[rp + m, cp:cp + n]
                for j in range(n):
                    c = row[j]
                    mx[j] = _max(mx[j], c)
                    mn[j] = _min(mn[j], c)
        dh = dhi[k, bi]
        dl = dlo[k, bi]
        if inner:
            for j in range(n):
                e = eb[j]
                u = _max(ub[j], (_max(_max(z0[j], z1[j]), mx[j]) - e) * invk_ - dh)
                ub[j] = u
                lb[j] = _max(lb[j], (_min(_min(z0[j], z1[j]), mn[j]) - e) * invk_ - dl)
        else:
            for j in range(n):
                e = eb[j]
                u = _max(ub[j], (_max(z0[j], z1[j]) - e) * invk_ - dh)
                ub[j] = u
                lb[j] = _max(lb[j], (_min(z0[j], z1[j]) - e) * invk_ - dl)
        if store:
            hk = hist[hi, bi]
            for j in range(n):
                hk[j] = ub[j]


def frame_geometry(geo, B, kc, cmaj2, cmin2, dtype):
    """The bins' geometry in the bounds' type, with the curvature drops of one frame (see :func:`bin_geometry`).

    The drops, as slopes ``kc d^2 / x`` at their least (``dhi``, for the
    upper bound) and their most (``dlo``): on column line ``k`` of bin
    ``b``, ``kc k (cmaj2 + u^2 cmin2)`` over the bin's ``u``; on a row-line
    stretch ``kc (x cmaj2 + m^2 cmin2 / x)``, each term at its least.
    """
    ia, fa, ib, fb, start, rows, xa, xb, ixa, ixb = geo
    nk = ia.shape[0]
    nb = 2 * B
    k = np.arange(nk, dtype=np.float64)[:, None]
    b = np.arange(-B, B, dtype=np.float64)[None, :]
    u2a, u2b = (b / B) ** 2, ((b + 1) / B) ** 2
    dhi = kc * k * (cmaj2 + np.minimum(u2a, u2b) * cmin2)
    dlo = kc * k * (cmaj2 + np.maximum(u2a, u2b) * cmin2)
    kq = np.repeat(np.arange(nk), np.diff(start[np.arange(nk + 1) * nb]))
    rdrop = kc * ((kq - 1 + xa) * cmaj2 + rows.astype(np.float64) ** 2 * cmin2 * ixb)
    invk = 1.0 / np.maximum(1.0, np.arange(nk, dtype=np.float64))
    t = lambda a: np.ascontiguousarray(a, dtype=dtype)  # noqa: E731
    return (ia, t(fa), ib, t(fb), start, rows, t(xa), t(xb), t(ixa), t(ixb), t(invk), t(dhi), t(dlo), t(rdrop))
