"""Total viewshed: how many cells each node of a map sees, and rasters of it.

:func:`visible_cell_counts` answers, for every node, the number of cells its
viewshed holds under the map's :class:`~terrainnav.visibility.VisibilityModel`
-- exactly ``viewshed(...).sum()`` for that node (its own cell included,
nodata never visible) -- without building any viewshed grid or visibility
matrix (see :mod:`terrainnav._kernels.total` for the method).  The work is
cut into a fixed number of tasks whatever the thread count, and the counts
are sums of integers, so the answer never depends on the threads.

:mod:`terrainnav.vantage_cover` chooses where to stand, starting from these counts.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_memory
from .errors import InvalidParameterError
from .visibility.options import TOLERANCE, curvature_coefficient, tolerance, window_half

#: Fixed number of work tasks of one counting pass (each owns one count row).
TASKS = 16
#: The horizon-bound sweep (``method="bounds"``) is chosen for ``los`` ranges of at least this many cells (major axis),
#: and, with no range (or one that reaches across the grid), for grids of at least this extent.
SWEEP_MIN_RANGE = 32
SWEEP_MIN_EXTENT = 96
#: Sweep: observers per run, direction bins per range cell (per cell of the grid's extent when the range does not
#: limit the lines: many end at the grid's edge, so a bin holds fewer targets), columns between two kept bounds.
_RUN = 1024
_BINS_PER_CELL = 1.0
_BINS_PER_CELL_UNLIMITED = 0.5
_HIST_STEP = 8
#: Sweep: proofs must clear their bound by this share of the largest height (rounding is far below).
_MARGIN = 1e-12
#: ... and, for float32 bounds, this share of the relief's scale on top (2**-24 is 6e-8); the bounds
#: are float32 while the heights' scale is below _F32_MAX_SCALE.
_MARGIN_F32 = 4e-6
_F32_MAX_SCALE = 1e30
METHODS = ("auto", "bounds", "offsets")
#: ``auto`` keeps to the offsets for heights beyond this (no terrain comes near it).
_MAX_SCALE = 1e100
#: At most this many kernel calls (progress steps) per pass ...
_CHUNKS = 64
#: ... each testing at least this many observer/target pairs (a parallel call costs thread wake-ups).
_CALL_PAIRS = 1 << 26


def map_model(m):
    """The :class:`VisibilityModel` of a map, or InvalidParameterError naming what is missing."""
    model = getattr(m, "visibility_model", None)
    if model is None:
        raise InvalidParameterError("the map has no visibility model; rebuild it with build-graph --visibility "
                                    "gate|los")
    return model


class _Setup:
    """Heights, tolerance and the model's kernel arguments on a terrain."""

    def __init__(self, terrain, model):
        model.check_terrain(terrain)
        self.model = model
        self.h = np.ascontiguousarray(np.where(terrain.valid, terrain.elevation, np.nan), dtype=np.float64)
        self.H, self.W = self.h.shape
        self.tol = tolerance(self.h)
        cs = terrain.cell_size
        self.cs2 = (cs[0] ** 2, cs[1] ** 2)
        rs = cs if model.range_units == "m" else (1.0, 1.0)
        self.rs2 = (rs[0] ** 2, rs[1] ** 2)
        rng = math.inf if model.max_range is None else float(model.max_range)
        self.range2 = rng * rng
        half = window_half(rng, rs) or (self.H, self.W)
        self.half = (min(half[0], self.H), min(half[1], self.W))
        self.kc = curvature_coefficient(model.curvature, model.refraction)

    def offsets(self, symmetric):
        """Offsets ``(dr, dc) != 0`` within range (and the 8 neighbours), one half-plane when ``symmetric``."""
        hr = min(self.half[0], self.H - 1)
        hc = min(self.half[1], self.W - 1)
        dr, dc = np.meshgrid(np.arange(-hr, hr + 1), np.arange(-hc, hc + 1), indexing="ij")
        dr, dc = dr.ravel(), dc.ravel()
        near = (np.abs(dr) <= 1) & (np.abs(dc) <= 1)
        keep = (near | (dr * dr * self.rs2[0] + dc * dc * self.rs2[1] <= self.range2)) & ((dr != 0) | (dc != 0))
        if symmetric:
            keep &= (dr > 0) | ((dr == 0) & (dc > 0))
        offs = np.stack([dr[keep], dc[keep]], axis=1).astype(np.int64)
        # long offsets first: the costly ones start early and the tasks end together
        order = np.argsort(-(offs[:, 0] ** 2 + offs[:, 1] ** 2), kind="stable")
        return np.ascontiguousarray(offs[order])


def pair_work(terrain, model) -> float:
    """Observer/target pairs a counting pass tests (about): valid cells x cells in range."""
    s = _Setup(terrain, model)
    n = float(np.isfinite(s.h).sum())
    if math.isinf(s.range2):
        return n * n
    area = math.pi * s.range2 / math.sqrt(s.rs2[0] * s.rs2[1])
    return n * min(n, area)


def cell_counts(terrain, model, *, progress=False, memory_limit=None, method="auto", stats=None):
    """Cells visible from every cell of ``terrain`` under ``model``: int64 (H, W), 0 on nodata.

    ``memory_limit`` (bytes) defaults to :func:`terrainnav._validation.memory_limit`;
    the per-task count rows are estimated against it first (BudgetExceeded).
    ``method`` (``los`` only; the answer is the same): ``"offsets"`` tests
    every pair offset by offset; ``"bounds"`` settles most pairs by horizon
    bounds and tests the rest; ``"auto"`` takes the bounds for
    ranges of :data:`SWEEP_MIN_RANGE` cells or more, and with no range (or
    one that reaches across the grid) on grids of :data:`SWEEP_MIN_EXTENT`
    cells or more.  ``stats``, a dict,
    receives the sweep's pair counts (proven visible, tested exactly, of
    them visible, crossing tests).
    """
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    s = _Setup(terrain, model)
    n = s.H * s.W
    valid = np.isfinite(s.h)
    if model.model == "gate":
        counts = _gate_counts(s, valid, progress, memory_limit)
    elif _use_sweep(s, method):
        from .coverage_sweep import sweep_cell_counts

        counts = sweep_cell_counts(s, progress, memory_limit, stats)
    else:
        counts = _los_counts(s, progress, memory_limit)
    counts = counts.reshape(s.H, s.W)
    counts[~valid] = 0
    assert counts.size == n
    return counts


def _use_sweep(s, method):
    if method == "offsets":
        return False
    if method == "bounds":
        return True
    if s.tol > _MAX_SCALE * TOLERANCE:
        # heights near the float range: the bounds' sums could overflow; the offsets
        # compute exactly what viewshed computes
        return False
    reach = min(max(s.half), max(s.H, s.W) - 1)
    return reach >= (SWEEP_MIN_RANGE if range_limits(s) else SWEEP_MIN_EXTENT)


def range_limits(s):
    """Whether the range ends some sight lines before the grid's edge (else it is as if unlimited)."""
    return math.isfinite(s.range2) and (s.half[0] < s.H - 1 or s.half[1] < s.W - 1)


def _bar(total, desc, progress):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="offset" if "los" in desc else "node")


def _los_counts(s, progress, memory_limit):
    from ._kernels.total import los_count_offsets

    m = s.model
    n = s.H * s.W
    symmetric = m.observer_height == m.target_height
    dtype = np.int32 if n < 2**31 else np.int64
    check_memory(TASKS * n * np.dtype(dtype).itemsize + 16 * n, f"a total viewshed of {s.H}x{s.W} cells "
                 f"({TASKS} count rows)", limit=memory_limit)
    # one half-plane of offsets: with equal heights a visible pair counts for
    # both cells, otherwise both directions are tested on the same crossings
    offs = s.offsets(True)
    acc = np.zeros((TASKS, n), dtype=dtype)
    bar = _bar(len(offs), "total viewshed (los)", progress)
    step = max(TASKS, -(-len(offs) // _CHUNKS), _CALL_PAIRS // n)
    try:
        for a in range(0, len(offs), step):
            chunk = offs[a:a + step]
            los_count_offsets(s.h, chunk, m.observer_height, m.target_height, s.tol, s.kc, s.cs2[0], s.cs2[1],
                              symmetric, not symmetric, acc)
            if bar is not None:
                bar.update(len(chunk))
    finally:
        if bar is not None:
            bar.close()
    counts = acc.sum(axis=0, dtype=np.int64)
    return counts + np.isfinite(s.h).ravel()  # the observer's own cell


def _gate_counts(s, valid, progress, memory_limit):
    from ._kernels.total import gate_counts

    wh, ww = min(s.H, 2 * s.half[0] + 1), min(s.W, 2 * s.half[1] + 1)
    check_memory(TASKS * wh * ww + 32 * s.H * s.W, f"a total viewshed of {s.H}x{s.W} cells", limit=memory_limit)
    obs_r, obs_c = np.nonzero(valid)
    obs_r, obs_c = obs_r.astype(np.int64), obs_c.astype(np.int64)
    out = np.zeros(len(obs_r), dtype=np.int64)
    bar = _bar(len(obs_r), "total viewshed (gate)", progress)
    cells = max(1, wh * ww)
    step = max(TASKS, -(-len(obs_r) // _CHUNKS), _CALL_PAIRS // cells)
    try:
        for a in range(0, len(obs_r), step):
            b = slice(a, a + step)
            gate_counts(s.h, obs_r[b], obs_c[b], s.model.observer_height, s.tol, s.rs2[0], s.rs2[1], s.range2,
                        s.half[0], s.half[1], TASKS, out[b])
            if bar is not None:
                bar.update(len(out[b]))
    finally:
        if bar is not None:
            bar.close()
    counts = np.zeros(s.H * s.W, dtype=np.int64)
    counts[obs_r * s.W + obs_c] = out
    return counts


def visible_cell_counts(m, *, progress=False, memory_limit=None):
    """Cells visible from each node of the map ``m``: int64 array, shape (n_nodes,).

    Under the map's visibility model (InvalidParameterError when it has
    none); ``counts[v] == viewshed(...).sum()`` for node ``v``.

    Examples
    --------
    >>> from terrainnav.map import Map
    >>> from terrainnav.terrain import Terrain
    >>> from terrainnav.graph import grid_graph
    >>> from terrainnav.visibility import VisibilityModel
    >>> t = Terrain.from_array([[0., 0., 0., 0., 0.], [0., 0., 0., 5., 0.]])
    >>> m = Map(t, grid_graph(t, 8), visibility_model=VisibilityModel("los"))
    >>> visible_cell_counts(m).tolist()   # the cell behind the 5 m block sees its 3 neighbours and itself
    [9, 9, 9, 10, 7, 8, 8, 8, 10, 4]
    """
    model = map_model(m)
    grid = cell_counts(m.terrain, model, progress=progress, memory_limit=memory_limit)
    rc = m.graph.node_rc
    return grid[rc[:, 0], rc[:, 1]]


def node_grid(m, values, nodata=-1):
    """``values`` (one per node) on the map's grid; cells without a node hold ``nodata``."""
    H, W = m.terrain.shape
    values = np.asarray(values)
    out = np.full((H, W), nodata, dtype=values.dtype)
    rc = m.graph.node_rc
    out[rc[:, 0], rc[:, 1]] = values
    return out
