"""Total viewshed counts against the oracle: the sum of each node's own viewshed.

:func:`terrainnav.coverage.visible_cell_counts` never builds a viewshed; each
count must equal ``viewshed(...).sum()`` for that node under the map's model
(own cell included, nodata never visible), cell for cell.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrainnav import _validation
from terrainnav.coverage import cell_counts, node_grid, visible_cell_counts
from terrainnav.georef import write_geotiff
from terrainnav.errors import BudgetExceeded, InvalidParameterError
from terrainnav.graph import grid_graph
from terrainnav.map import Map
from terrainnav.terrain import Terrain
from terrainnav.visibility import VisibilityModel, viewshed


def _oracle(terrain, model):
    h = np.where(terrain.valid, terrain.elevation, np.nan)
    out = np.zeros(terrain.shape, dtype=np.int64)
    for r, c in zip(*np.nonzero(terrain.valid)):
        out[r, c] = viewshed(h, r, c, cell_size=terrain.cell_size, **model.build_kwargs()).sum()
    return out


@st.composite
def grids(draw):
    H = draw(st.integers(1, 7))
    W = draw(st.integers(2, 7))
    # integer heights give exact ties (grazing lines), which the tolerance must settle alike
    z = np.array(draw(st.lists(st.integers(0, 6), min_size=H * W, max_size=H * W)), dtype=np.float64).reshape(H, W)
    z *= draw(st.sampled_from([1.0, 0.7, 13.0]))
    hole = np.array(draw(st.lists(st.booleans(), min_size=H * W, max_size=H * W))).reshape(H, W)
    hole &= draw(st.integers(0, 3)) == 0  # nodata in a quarter of the grids
    z[hole] = np.nan
    if not np.isfinite(z).any():
        z[0, 0] = 1.0
    cs = draw(st.sampled_from([(1.0, 1.0), (30.0, 30.0), (20.0, 35.0)]))
    return Terrain.from_array(z, cell_size=cs)


@st.composite
def models(draw):
    kind = draw(st.sampled_from(["los", "gate"]))
    oh = draw(st.sampled_from([0.0, 0.5, 2.0, 20.0]))
    rng = draw(st.sampled_from([None, 0.0, 1.5, 2.0, 3.6]))
    if kind == "gate":
        return VisibilityModel("gate", observer_height=oh, max_range=rng)
    th = draw(st.sampled_from([0.0, oh, 1.0]))
    return VisibilityModel("los", observer_height=oh, target_height=th, max_range=rng)


@settings(max_examples=150, deadline=None)
@given(grids(), models())
def test_counts_equal_summed_viewsheds(terrain, model):
    assert np.array_equal(cell_counts(terrain, model), _oracle(terrain, model))


@st.composite
def sweep_models(draw):
    oh = draw(st.sampled_from([0.0, 0.5, 2.0, 20.0]))
    th = draw(st.sampled_from([0.0, oh, 1.0]))
    rng = draw(st.sampled_from([None, 0.0, 1.0, 2.0, 3.6, 5.0, 9.0]))
    return VisibilityModel("los", observer_height=oh, target_height=th, max_range=rng)


@settings(max_examples=150, deadline=None)
@given(grids(), sweep_models())
def test_sweep_equals_summed_viewsheds(terrain, model):
    # the horizon-bound sweep proves pairs visible or hidden by bounds and tests
    # the rest: its counts must be the oracle's exactly, ties and nodata included
    assert np.array_equal(cell_counts(terrain, model, method="bounds"), _oracle(terrain, model))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 6), st.integers(2, 9),
       st.lists(st.one_of(st.floats(-1e300, 1e300), st.sampled_from([0.0, 5e-324, -1e-300, np.nan])), min_size=54,
                max_size=54),
       st.sampled_from([0.0, 1.0, 1e200]), st.sampled_from([None, 2.0, 6.0]))
def test_sweep_hostile_heights(H, W, values, oh, rng):
    # heights across the float range (overflowing sums, subnormals, nodata):
    # never a crash, and the same counts as the offsets, which compute what viewshed does
    z = np.array(values[:H * W], dtype=np.float64).reshape(H, W)
    if not np.isfinite(z).any():
        z[0, 0] = 0.0
    t = Terrain.from_array(z)
    m = VisibilityModel("los", observer_height=oh, max_range=rng)
    assert np.array_equal(cell_counts(t, m, method="bounds"), cell_counts(t, m, method="offsets"))


@pytest.mark.parametrize("seed, th", [(11, 0.0), (12, 20.0)])
def test_sweep_bounds_settle_most_pairs(seed, th):
    # smooth hills: most visible pairs must be proven by the bounds (the
    # exact tests are the exception), and the counts still exact
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(36, 40)).cumsum(axis=0).cumsum(axis=1)
    t = Terrain.from_array(z * 2.0, cell_size=(30.0, 30.0))
    m = VisibilityModel("los", observer_height=20.0, target_height=th, max_range=16.0)
    stats = {}
    got = cell_counts(t, m, method="bounds", stats=stats)
    assert np.array_equal(got, _oracle(t, m))
    visible_pairs = (got.sum() - got.size) // (2 if th == 20.0 else 1)
    assert stats["proven_visible"] + stats["tested_visible"] <= visible_pairs
    assert stats["proven_visible"] > 0.5 * visible_pairs
    assert np.array_equal(got, cell_counts(t, m, method="offsets"))


@pytest.mark.parametrize("seed, th", [(21, 0.0), (22, 30.0)])
def test_sweep_curvature(seed, th):
    # kilometre cells: the Earth's drop decides many pairs, and the sweep's
    # bounds, lowered by it, must still give the oracle's counts
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(14, 17)).cumsum(axis=1) * 15.0 + 400.0
    z[3, 4] = np.nan
    t = Terrain.from_array(z, cell_size=(1000.0, 800.0), crs="EPSG:32617",
                           transform=(800.0, 0.0, 500000.0, 0.0, -1000.0, 4000000.0))
    flat = VisibilityModel("los", observer_height=30.0, target_height=th, max_range=9.0)
    curved = VisibilityModel("los", observer_height=30.0, target_height=th, max_range=9.0, curvature=True)
    want = _oracle(t, curved)
    assert not np.array_equal(want, _oracle(t, flat))
    assert np.array_equal(cell_counts(t, curved, method="bounds"), want)


@st.composite
def tilted_planes(draw):
    # a tilted plane at some altitude, a few cells bumped by far less than the
    # relief: most sight lines graze within float32's rounding of their bounds
    H, W = draw(st.integers(3, 10)), draw(st.integers(3, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    base = draw(st.sampled_from([0.0, 20.0, 3000.0, 1e5, 1e7]))
    r, c = np.mgrid[:H, :W]
    z = base + draw(st.sampled_from([0.37, -0.2, 0.0])) * r + 0.11 * c
    z += (rng.random((H, W)) < 0.3) * rng.normal(size=(H, W)) * draw(st.sampled_from([1e-4, 1e-2]))
    return Terrain.from_array(z, cell_size=(30.0, 30.0))


@settings(max_examples=80, deadline=None)
@given(tilted_planes(), st.sampled_from([0.0, 2.0, 20.0]), st.sampled_from([0.0, 1.0]))
def test_sweep_float32_bounds_on_near_ties(terrain, oh, th):
    # the bounds are float32 on heights shifted to the relief's middle; their
    # margin must clear float32's rounding whatever the altitude
    m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=8.0)
    stats = {}
    assert np.array_equal(cell_counts(terrain, m, method="bounds", stats=stats), _oracle(terrain, m))
    assert stats["bounds_type"] == "float32"


@pytest.mark.parametrize("base", [1e16, 1e20])
@pytest.mark.parametrize("seed", range(3))
def test_sweep_float32_bounds_at_huge_altitudes(base, seed):
    # heights a few float64 units apart at an altitude float32 can still hold: the
    # relief is in the rounding of the altitude, and the counts must stay the oracle's
    rng = np.random.default_rng(seed)
    ulp = np.spacing(base)
    z = base + ulp * (rng.integers(0, 12, size=(9, 11)) + 3 * np.mgrid[:9, :11][1])
    t = Terrain.from_array(z, cell_size=(30.0, 30.0))
    for oh, th in ((0.0, 0.0), (2.5 * ulp, 0.0), (20.0, 1.0)):
        m = VisibilityModel("los", observer_height=oh, target_height=th, max_range=8.0)
        stats = {}
        assert np.array_equal(cell_counts(t, m, method="bounds", stats=stats), _oracle(t, m))
        assert stats["bounds_type"] == "float32"


def test_sweep_float32_margin_is_needed(monkeypatch):
    # the case above with a margin fit for float64 rounding only: the proofs go wrong,
    # so the float32 margin is what keeps the counts exact
    from terrainnav import coverage_sweep

    rng = np.random.default_rng(0)
    r, c = np.mgrid[:9, :11]
    z = 0.37 * r + 0.11 * c + (rng.random((9, 11)) < 0.3) * rng.normal(size=(9, 11)) * 1e-4
    t = Terrain.from_array(z, cell_size=(30.0, 30.0))
    m = VisibilityModel("los", max_range=8.0)
    want = _oracle(t, m)
    assert np.array_equal(cell_counts(t, m, method="bounds"), want)
    monkeypatch.setattr(coverage_sweep, "_MARGIN_F32", 1e-9)
    assert not np.array_equal(cell_counts(t, m, method="bounds"), want)


def test_sweep_refusals():
    t = Terrain.from_array(np.zeros((6, 6)))
    with pytest.raises(InvalidParameterError, match="method"):
        cell_counts(t, VisibilityModel("los"), method="fast")
    with pytest.raises(BudgetExceeded, match="sweep"):
        cell_counts(t, VisibilityModel("los", max_range=3.0), method="bounds", memory_limit=1000)


@pytest.mark.parametrize("model", [
    VisibilityModel("los", observer_height=2.0, max_range=90.0, range_units="m", curvature=True),
    VisibilityModel("los", observer_height=5.0, target_height=1.0, max_range=4.0),
    VisibilityModel("gate", observer_height=1.0, max_range=70.0, range_units="m"),
])
def test_metre_range_and_curvature(model):
    rng = np.random.default_rng(4)
    z = rng.normal(size=(9, 11)).cumsum(axis=0) * 8 + 300
    z[2, 3] = np.nan
    t = Terrain.from_array(z, cell_size=(30.0, 25.0), crs="EPSG:32617",
                           transform=(25.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0))
    assert np.array_equal(cell_counts(t, model), _oracle(t, model))


@pytest.mark.parametrize("seed, shape, model", [
    (1, (26, 41), VisibilityModel("los", observer_height=20.0)),
    (2, (26, 41), VisibilityModel("los", observer_height=20.0, target_height=20.0, max_range=12.0)),
    (3, (14, 90), VisibilityModel("los", observer_height=2.0, max_range=600.0, range_units="m", curvature=True)),
    (4, (14, 90), VisibilityModel("los", observer_height=5.0, target_height=5.0)),
])
def test_rows_of_many_observers(seed, shape, model):
    # rows long enough that the kernel's dense passes, compacted passes and the
    # switch between them all run, on short rows (joined into one run) and long
    # ones (a block each); smooth and rough terrain, a nodata patch
    rng = np.random.default_rng(seed)
    z = rng.normal(size=shape).cumsum(axis=0).cumsum(axis=1) * 0.5 + rng.normal(size=shape) * 3
    z[5:8, 30:33] = np.nan
    t = Terrain.from_array(z, cell_size=(30.0, 30.0), crs="EPSG:32617",
                           transform=(30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0))
    want = _oracle(t, model)
    assert np.array_equal(cell_counts(t, model, method="offsets"), want)
    assert np.array_equal(cell_counts(t, model, method="bounds"), want)


def test_node_counts_and_thread_independence():
    import numba

    rng = np.random.default_rng(7)
    t = Terrain.from_array(rng.normal(size=(12, 10)).cumsum(axis=1) * 3)
    m = Map(t, grid_graph(t, 8), visibility_model=VisibilityModel("los", observer_height=1.0))
    want = _oracle(t, m.visibility_model)[m.graph.node_rc[:, 0], m.graph.node_rc[:, 1]]
    old = numba.get_num_threads()
    try:
        for n in sorted({1, old}):
            numba.set_num_threads(n)
            assert np.array_equal(visible_cell_counts(m), want)
            assert np.array_equal(cell_counts(t, m.visibility_model, method="bounds").ravel()[
                m.graph.node_rc[:, 0] * t.shape[1] + m.graph.node_rc[:, 1]], want)
    finally:
        numba.set_num_threads(old)


def test_refusals(tmp_path):
    t = Terrain.from_array(np.zeros((6, 6)))
    with pytest.raises(InvalidParameterError, match="no visibility model"):
        visible_cell_counts(Map(t, grid_graph(t, 8)))
    with pytest.raises(BudgetExceeded, match="total viewshed"):
        cell_counts(t, VisibilityModel("los"), memory_limit=1000)
    old = _validation.set_memory_limit(1000)
    try:
        with pytest.raises(BudgetExceeded):
            cell_counts(t, VisibilityModel("los"))
    finally:
        _validation.set_memory_limit(old)


def test_geotiff_on_the_map_grid(tmp_path):
    import rasterio

    t = Terrain.from_array(np.arange(12.0).reshape(3, 4), cell_size=(30.0, 30.0), crs="EPSG:32617",
                           transform=(30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0))
    m = Map(t, grid_graph(t, 8), visibility_model=VisibilityModel("gate"))
    counts = visible_cell_counts(m)
    write_geotiff(tmp_path / "v.tif", node_grid(m, counts).astype(np.int32), t.transform, t.crs, nodata=-1,
                  description="visible cells")
    with rasterio.open(tmp_path / "v.tif") as ds:
        assert ds.crs.to_string() == "EPSG:32617"
        assert tuple(ds.transform)[:6] == t.transform
        assert np.array_equal(ds.read(1), counts.reshape(3, 4))


# -- where to stand ---------------------------------------------------------------
from itertools import combinations  # noqa: E402

from terrainnav.vantage_cover import greedy_cover, within_mask  # noqa: E402


def _sheds(m):
    t = m.terrain
    h = np.where(t.valid, t.elevation, np.nan)
    rc = m.graph.node_rc
    return [viewshed(h, r, c, cell_size=t.cell_size, **m.visibility_model.build_kwargs()) for r, c in rc]


@settings(max_examples=40, deadline=None)
@given(grids(), models(), st.integers(1, 3))
def test_greedy_within_bound_of_brute_force(terrain, model, k):
    m = Map(terrain, grid_graph(terrain, 8), visibility_model=model)
    k = min(k, m.graph.n_nodes)
    sheds = _sheds(m)
    best = max(np.logical_or.reduce([sheds[v] for v in combo]).sum()
               for combo in combinations(range(len(sheds)), k))
    c = greedy_cover(m, k)
    assert c.covered >= (1 - 1 / np.e) * best
    # the lazy picks are the plain greedy's (ties to the lower node id), gains included
    cov = np.zeros(terrain.shape, dtype=bool)
    plain_done = []
    for v, gain in zip(c.nodes, c.gains):
        plain = [-1 if u in c.nodes[:len(plain_done)] else int((s & ~cov).sum()) for u, s in enumerate(sheds)]
        plain_done.append(v)
        assert v == int(np.argmax(plain)) and gain == max(plain)
        cov |= sheds[v]
    assert np.array_equal(c.seen_by, sum(sheds[v].astype(np.int32) for v in c.nodes))


def test_separation_and_within():
    rng = np.random.default_rng(3)
    t = Terrain.from_array(rng.normal(size=(10, 12)).cumsum(axis=0) * 2, cell_size=(30.0, 30.0))
    m = Map(t, grid_graph(t, 8), visibility_model=VisibilityModel("los", observer_height=2.0, max_range=4.0))
    c = greedy_cover(m, 4, min_separation=95.0)
    rc = m.graph.node_rc[c.nodes] * 30.0
    d = np.sqrt(((rc[:, None] - rc[None]) ** 2).sum(-1))
    assert len(c.nodes) == 4 and d[np.triu_indices(4, 1)].min() >= 95.0
    box = {"type": "Polygon", "coordinates": [[[0, 0], [0, 4], [3, 4], [3, 0], [0, 0]]]}
    mask = within_mask(t, m.graph, {**box, "coords": "rowcol"})
    assert mask.sum() == 12  # rows 0-2, cols 0-3
    c = greedy_cover(m, 3, within=mask)
    assert all(mask[v] for v in c.nodes)
    with pytest.raises(InvalidParameterError, match="only 12 nodes inside"):
        greedy_cover(m, 13, within=mask)
    far = {"type": "Polygon", "coordinates": [[[50, 50], [50, 60], [60, 60], [50, 50]]], "coords": "rowcol"}
    with pytest.raises(InvalidParameterError, match="holds no node"):
        within_mask(t, m.graph, far)
    with pytest.raises(InvalidParameterError, match="no georeferencing"):
        within_mask(t, m.graph, box)
    with pytest.raises(InvalidParameterError, match="no visibility model"):
        greedy_cover(Map(t, m.graph), 1)


def test_auto_takes_the_bounds_where_they_pay():
    # a limiting range of 32 cells or more, or no range on a grid of 96 cells or more: the
    # bounds (they fill ``stats``); below that the offsets. Both give the same counts.
    rng = np.random.default_rng(5)
    for shape, max_range, bounds in (((4, 97), None, True), ((4, 96), None, False), ((4, 97), 500.0, True),
                                     ((40, 40), 32.0, True), ((40, 40), 31.0, False)):
        t = Terrain.from_array(rng.normal(0.0, 5.0, shape))
        m = VisibilityModel("los", observer_height=2.0, max_range=max_range)
        stats = {}
        got = cell_counts(t, m, stats=stats)
        assert bool(stats) == bounds, (shape, max_range)
        assert np.array_equal(got, cell_counts(t, m, method="offsets"))
