"""The numba visibility kernels against slow, obviously-right pure Python.

The references below re-derive each model from its written definition
(docs/visibility.md) with exact rational positions (``fractions.Fraction``)
and no shared code with the kernels:

- ``los``: list every crossing of the segment with a row or column line,
  interpolate the terrain there, compare with the sight line;
- ``gate``: test every cell's open square against the open segment.

They are compared cell for cell on many small random terrains (Hypothesis),
including integer heights (ties), nodata, ranges, curvature and 1xN grids.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from terrainnav.visibility import EARTH_RADIUS, TOLERANCE, viewshed


def _tol(h):
    f = h[np.isfinite(h)]
    return TOLERANCE * max(1.0, float(np.abs(f).max()) if f.size else 1.0)


def _in_range(dr, dc, max_range, rs):
    return max_range is None or (dr * rs[0]) ** 2 + (dc * rs[1]) ** 2 <= max_range ** 2


def terrain_at(h, r, c):
    """Height at a point on a row or column line (exact rational r, c); NaN if nodata is used."""
    ri, ci = math.floor(r), math.floor(c)
    fr, fc = r - ri, c - ci
    if fr == 0 and fc == 0:
        return h[ri, ci]
    if fr == 0:  # on row line ri, between columns ci and ci + 1
        a, b, f = h[ri, ci], h[ri, ci + 1], fc
    else:        # on column line ci, between rows ri and ri + 1
        assert fc == 0
        a, b, f = h[ri, ci], h[ri + 1, ci], fr
    if np.isnan(a) or np.isnan(b):
        return np.nan
    return (1 - float(f)) * a + float(f) * b


def ref_los(h, r0, c0, observer_height=0.0, target_height=0.0, max_range=None, cell_size=(1.0, 1.0),
            curvature=False, refraction=0.13, range_units="cells"):
    H, W = h.shape
    tol = _tol(h)
    kc = (1 - refraction) / (2 * EARTH_RADIUS) if curvature else 0.0
    rs = cell_size if range_units == "m" else (1.0, 1.0)
    ze = h[r0, c0] + observer_height
    out = np.zeros((H, W), bool)
    for r1 in range(H):
        for c1 in range(W):
            if np.isnan(h[r1, c1]):
                continue
            dr, dc = r1 - r0, c1 - c0
            if abs(dr) <= 1 and abs(dc) <= 1:
                out[r1, c1] = True
                continue
            if not _in_range(dr, dc, max_range, rs):
                continue
            d2 = (dr * cell_size[0]) ** 2 + (dc * cell_size[1]) ** 2
            zt = h[r1, c1] + target_height - kc * d2
            ts = set()
            for r in range(min(r0, r1) + 1, max(r0, r1)):
                ts.add(Fraction(r - r0, dr))
            for c in range(min(c0, c1) + 1, max(c0, c1)):
                ts.add(Fraction(c - c0, dc))
            visible = True
            for t in sorted(ts):
                z = terrain_at(h, r0 + t * dr, c0 + t * dc) - kc * float(t) ** 2 * d2
                if z > ze + float(t) * (zt - ze) + tol:
                    visible = False
                    break
            out[r1, c1] = visible
    return out


def _open_interval(p0, d, lo, hi):
    """t-interval where lo < p0 + t*d < hi (open), or None if empty / all."""
    if d == 0:
        return (None, None) if lo < p0 < hi else "empty"
    a, b = (lo - p0) / d, (hi - p0) / d
    return (min(a, b), max(a, b))


def segment_enters_cell(r0, c0, r1, c1, i, j):
    """Does the open segment (r0,c0)-(r1,c1) meet the open unit square centred on (i, j)?"""
    lo, hi = Fraction(0), Fraction(1)
    half = Fraction(1, 2)
    for p0, d, centre in ((r0, r1 - r0, i), (c0, c1 - c0, j)):
        iv = _open_interval(Fraction(p0), Fraction(d), centre - half, centre + half)
        if iv == "empty":
            return False
        if iv[0] is not None:
            lo, hi = max(lo, iv[0]), min(hi, iv[1])
    return lo < hi


def ref_gate(h, r0, c0, observer_height=0.0, max_range=None, cell_size=(1.0, 1.0), range_units="cells"):
    H, W = h.shape
    thr = h[r0, c0] + observer_height + _tol(h)
    rs = cell_size if range_units == "m" else (1.0, 1.0)
    out = np.zeros((H, W), bool)
    for r1 in range(H):
        for c1 in range(W):
            if np.isnan(h[r1, c1]):
                continue
            dr, dc = r1 - r0, c1 - c0
            if abs(dr) <= 1 and abs(dc) <= 1:
                out[r1, c1] = True
                continue
            if not _in_range(dr, dc, max_range, rs):
                continue
            out[r1, c1] = not any(
                h[i, j] > thr and segment_enters_cell(r0, c0, r1, c1, i, j)
                for i in range(min(r0, r1), max(r0, r1) + 1)
                for j in range(min(c0, c1), max(c0, c1) + 1)
                if (i, j) != (r1, c1) and not np.isnan(h[i, j]))
    return out


# -- random terrains -----------------------------------------------------------

@st.composite
def terrains(draw, max_side=7):
    H = draw(st.integers(1, max_side))
    W = draw(st.integers(2 if H == 1 else 1, max_side))
    kind = draw(st.sampled_from(["int", "float"]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    h = rng.integers(0, 4, (H, W)).astype(float) if kind == "int" else rng.normal(0, 3, (H, W))
    if draw(st.booleans()):
        h[rng.random((H, W)) < 0.15] = np.nan
    valid = np.argwhere(~np.isnan(h))
    if len(valid) == 0:
        h[0, 0] = 0.0
        valid = np.array([[0, 0]])
    r0, c0 = valid[draw(st.integers(0, len(valid) - 1))]
    return h, int(r0), int(c0)


ranges = st.one_of(st.none(), st.floats(0, 9).map(lambda x: round(x, 2)), st.sampled_from([2.0, 5.0, 8 ** 0.5]))
heights = st.sampled_from([0.0, 0.5, 1.0, 3.0])
SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(terrains(), heights, heights, ranges)
def test_los_matches_reference(t, oh, th, max_range):
    h, r0, c0 = t
    got = viewshed(h, r0, c0, model="los", observer_height=oh, target_height=th, max_range=max_range)
    np.testing.assert_array_equal(got, ref_los(h, r0, c0, oh, th, max_range))


@SETTINGS
@given(terrains(), heights, ranges)
def test_gate_matches_reference(t, oh, max_range):
    h, r0, c0 = t
    got = viewshed(h, r0, c0, model="gate", observer_height=oh, max_range=max_range)
    np.testing.assert_array_equal(got, ref_gate(h, r0, c0, oh, max_range))


def _on_axis_or_diagonal(shape, r0, c0):
    r, c = np.indices(shape)
    dr, dc = r - r0, c - c0
    return (dr == 0) | (dc == 0) | (abs(dr) == abs(dc))


@SETTINGS
@given(terrains(max_side=9), heights, heights, ranges, st.booleans())
def test_sweep_is_exact_on_axes_and_diagonals(t, oh, th, max_range, curved):
    # The horizon sweep (method="sweep") is an approximation, but along the 8 axis and
    # diagonal rays every crossing of the exact rule is a cell centre and each cell's
    # horizon comes from the one cell before it: there it must be exact.  Elsewhere it
    # must keep the rules every model keeps (neighbours seen, nodata and out-of-range not).
    h, r0, c0 = t
    kw = dict(observer_height=oh, target_height=th, max_range=max_range)
    if curved:
        h = h * 5.0
        kw.update(cell_size=(2000.0, 1500.0), curvature=True)
    got = viewshed(h, r0, c0, method="sweep", **kw)
    want = ref_los(h, r0, c0, **kw)
    line = _on_axis_or_diagonal(h.shape, r0, c0)
    np.testing.assert_array_equal(got[line], want[line])
    r, c = np.indices(h.shape)
    ring = (abs(r - r0) <= 1) & (abs(c - c0) <= 1) & ~np.isnan(h)
    assert got[ring].all()
    assert not got[np.isnan(h)].any()
    if max_range is not None:
        far = (r - r0) ** 2 + (c - c0) ** 2 > max_range ** 2
        assert not got[far & ~ring].any()


@settings(max_examples=100, deadline=None)
@given(terrains(max_side=6), st.sampled_from([(1.0, 1.0), (30.0, 20.0), (2.5, 4.0)]), ranges)
def test_range_in_metres_matches_reference(t, cell_size, max_range):
    h, r0, c0 = t
    if max_range is not None:
        max_range *= 10
    for model, ref in (("los", ref_los), ("gate", ref_gate)):
        got = viewshed(h, r0, c0, model=model, max_range=max_range, cell_size=cell_size, range_units="m")
        np.testing.assert_array_equal(got, ref(h, r0, c0, max_range=max_range, cell_size=cell_size,
                                               range_units="m"))


@settings(max_examples=100, deadline=None)
@given(terrains(max_side=6), st.floats(0.0, 0.3))
def test_los_curvature_matches_reference(t, refraction):
    h, r0, c0 = t
    h = h * 5.0  # metres; 2 km cells make the Earth's curve matter (about 0.3 m per cell near the observer)
    cs = (2000.0, 1500.0)
    got = viewshed(h, r0, c0, model="los", cell_size=cs, curvature=True, refraction=refraction)
    np.testing.assert_array_equal(got, ref_los(h, r0, c0, cell_size=cs, curvature=True, refraction=refraction))


def test_curvature_hides_a_far_low_target():
    # Flat sea-level ground, 1 km cells, eye on the ground, 1 m targets: with k = (1 - 0.13) / 2R
    # the ground 1 km out (the first crossing) hides a target at d once k d^2 (1 - 1000/d) > 1,
    # i.e. from d = 5 km on.
    h = np.zeros((1, 11))
    flat = viewshed(h, 0, 0, cell_size=(1000.0, 1000.0), target_height=1.0)
    curved = viewshed(h, 0, 0, cell_size=(1000.0, 1000.0), target_height=1.0, curvature=True)
    assert flat.all()
    assert curved[0, :5].all() and not curved[0, 5:].any()
    np.testing.assert_array_equal(curved, ref_los(h, 0, 0, 0.0, 1.0, cell_size=(1000.0, 1000.0), curvature=True))


@pytest.mark.parametrize("model", ["los", "gate"])
def test_larger_random_terrain_every_observer(model):
    rng = np.random.default_rng(7)
    h = np.cumsum(rng.normal(0, 1, (9, 11)), axis=1)
    h[rng.random(h.shape) < 0.05] = np.nan
    ref = ref_los if model == "los" else ref_gate
    for r0, c0 in np.argwhere(~np.isnan(h))[::3]:
        np.testing.assert_array_equal(viewshed(h, r0, c0, model=model), ref(h, int(r0), int(c0)))


def test_reference_segment_cell_rule_by_hand():
    # the diagonal passes the corner between (0, 1) and (1, 0) without entering either
    assert not segment_enters_cell(0, 0, 2, 2, 0, 1)
    assert segment_enters_cell(0, 0, 2, 2, 1, 1)
    assert segment_enters_cell(0, 0, 1, 3, 0, 1)      # slope 1/3 passes through (0, 1) ...
    assert not segment_enters_cell(0, 0, 1, 3, 1, 1)  # ... and through the corner at (0.5, 1.5)
    assert not segment_enters_cell(0, 0, 0, 4, 1, 2)  # an axis ray stays in its row
