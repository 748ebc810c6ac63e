"""Exact GIS line of sight (model ``los``), one target at a time.

Geometry (see docs/visibility.md): cell ``(r, c)`` is the point ``(r, c)``
carrying height ``h[r, c]``; NaN is nodata.  The sight line runs from the
eye ``(r0, c0, h0 + observer_height)`` to ``(r1, c1, h1 + target_height)``.
The terrain between them is sampled at every point where the segment
crosses a row line (integer row) or a column line (integer column),
strictly between its ends.  At a crossing the height is interpolated
linearly between the two cells of that line it falls between (a crossing
exactly on a cell uses that cell).  A crossing whose interpolation touches a
nodata cell is ignored: nodata never blocks.  The target is hidden when some
crossing is more than ``tol`` above the sight line.  With curvature, every
height at horizontal distance ``d`` (metres) from the observer is lowered by
``kcurv * d**2``.

All positions along the segment are exact integer ratios (``k/|dr|`` and
``k/|dc|``), so which cells a crossing uses never depends on rounding.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import observer_row


@njit(cache=True, nogil=True)
def los_target(h, r0, c0, r1, c1, ze, zt, tol, kcurv, d2m):
    """True when ``(r1, c1)`` is visible from ``(r0, c0)``.

    ``ze`` is the eye height, ``zt`` the target top (both already lowered
    for curvature), ``d2m`` the squared observer-target distance in metres.
    """
    dr = r1 - r0
    dc = c1 - c0
    adr = abs(dr)
    adc = abs(dc)
    sr = 1 if dr > 0 else -1
    sc = 1 if dc > 0 else -1
    dz = zt - ze
    curv = kcurv != 0.0
    # row-line crossings: rows r0 + sr*k, k = 1 .. |dr|-1, at t = k/|dr|
    for k in range(1, adr):
        num = k * adc
        q = num // adr
        rem = num - q * adr
        r = r0 + sr * k
        c = c0 + sc * q
        if rem == 0:
            z = h[r, c]
        else:
            f = rem / adr
            a = h[r, c]
            z = a + f * (h[r, c + sc] - a)
        t = k / adr
        if curv:
            z -= kcurv * t * t * d2m
        if z > ze + t * dz + tol:
            return False
    # column-line crossings: cols c0 + sc*k, k = 1 .. |dc|-1, at t = k/|dc|
    for k in range(1, adc):
        num = k * adr
        q = num // adc
        rem = num - q * adc
        c = c0 + sc * k
        r = r0 + sr * q
        if rem == 0:
            z = h[r, c]
        else:
            f = rem / adc
            a = h[r, c]
            z = a + f * (h[r + sr, c] - a)
        t = k / adc
        if curv:
            z -= kcurv * t * t * d2m
        if z > ze + t * dz + tol:
            return False
    return True


@njit(cache=True, nogil=True)
def los_window(h, r0, c0, oh, th, tol, kcurv, csr2, csc2, rsr2, rsc2, range2, rlo, clo, out):
    """Viewshed of ``(r0, c0)`` over the window ``out`` (cells ``rlo.., clo..``).

    ``csr2, csc2``: squared cell size in metres (curvature); ``rsr2, rsc2``:
    squared cell size in range units; ``range2``: squared range (inf: none).
    """
    wh, ww = out.shape
    ze = h[r0, c0] + oh
    for i in range(wh):
        r1 = rlo + i
        dr = r1 - r0
        for j in range(ww):
            c1 = clo + j
            dc = c1 - c0
            z1 = h[r1, c1]
            if z1 != z1:  # nodata is never visible
                out[i, j] = False
                continue
            if abs(dr) <= 1 and abs(dc) <= 1:
                out[i, j] = True
                continue
            if dr * dr * rsr2 + dc * dc * rsc2 > range2:
                out[i, j] = False
                continue
            d2m = dr * dr * csr2 + dc * dc * csc2
            zt = z1 + th - kcurv * d2m
            out[i, j] = los_target(h, r0, c0, r1, c1, ze, zt, tol, kcurv, d2m)


@njit(cache=True, parallel=True)
def los_block(h, obs, obs_r, obs_c, oh, th, tol, kcurv, csr2, csc2, rsr2, rsc2, range2, half_r, half_c,
              node_of_cell, node_rc, indptr, indices, edge_id, counts, buf):
    """Visible edges of many observers at once (``prange``; one row of ``buf`` each).

    Observer ``b`` at ``(obs_r[b], obs_c[b])`` looks over the window of
    half-size ``(half_r, half_c)`` around it; the ids of its visible edges go
    to ``buf[b, :counts[b]]``.
    """
    H, W = h.shape
    for b in prange(len(obs_r)):
        r0 = obs_r[b]
        c0 = obs_c[b]
        rlo = max(0, r0 - half_r)
        rhi = min(H, r0 + half_r + 1)
        clo = max(0, c0 - half_c)
        chi = min(W, c0 + half_c + 1)
        vis = np.zeros((rhi - rlo, chi - clo), dtype=np.bool_)
        los_window(h, r0, c0, oh, th, tol, kcurv, csr2, csc2, rsr2, rsc2, range2, rlo, clo, vis)
        counts[b] = observer_row(vis, rlo, clo, obs[b], node_of_cell, node_rc, indptr, indices, edge_id, buf[b])


@njit(cache=True, parallel=True)
def los_rows(h, obs_r, obs_c, oh, th, tol, kcurv, csr2, csc2, rsr2, rsc2, range2, out):
    """Full viewsheds of many observers: ``out[b]`` is observer ``b``'s (H, W) grid."""
    for b in prange(len(obs_r)):
        los_window(h, obs_r[b], obs_c[b], oh, th, tol, kcurv, csr2, csc2, rsr2, rsc2, range2,
                   0, 0, out[b])


def earth_curvature_coefficient(refraction, radius=6371008.8):
    """``(1 - refraction) / (2 R)``: metres of drop per squared metre of distance."""
    return (1.0 - refraction) / (2.0 * radius)

