"""GIS layers of a map: GeoTIFFs on the map's grid and CRS, for QGIS and friends.

:func:`write_layers` writes, into one folder, all or none:

- ``elevation.tif``: the DEM's elevation in metres (float32);
- ``slope.tif``: slope in degrees by Horn's method, as ``gdaldem slope
  -compute_edges`` computes it (:func:`horn_slope`);
- ``cost.tif``: the mean cost of the steps out of each cell, in the map's
  cost unit (seconds for a ``tobler`` map);
- ``visible.tif``: edges each node sees (int32), when the map has visibility
  (stored, or on demand when computing every view is affordable);
- ``visible_cells.tif``: cells each node sees, its own included (int32), when
  the map has a visibility model: the exact total viewshed of
  :func:`terrainnav.coverage.visible_cell_counts`.

Cells without data are nodata (``-9999`` for the float layers, ``-1`` for
``visible.tif`` and ``visible_cells.tif``).  The files are written by :func:`terrainnav.georef.write_geotiff`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InvalidParameterError

#: The layers :func:`write_layers` can write, in order.
LAYERS = ("elevation", "slope", "cost", "visible", "visible_cells")
#: Nodata of the float layers and of the count layers.
NODATA_FLOAT, NODATA_INT = -9999.0, -1


def horn_slope(elevation, valid, cell_size):
    """Slope in degrees of each cell by Horn's (1981) method, NaN where ``valid`` is False.

    With the 3 x 3 window ``a b c / d e f / g h i`` around ``e`` (row 0 north),
    ``dz/dx = ((c + 2f + i) - (a + 2d + g)) / (8 col_size)`` and
    ``dz/dy = ((g + 2h + i) - (a + 2b + c)) / (8 row_size)``; the slope is
    ``atan(hypot(dz/dx, dz/dy))``.  A neighbour outside the grid or without
    data takes the centre's value (``gdaldem slope -compute_edges``).

    >>> z = np.add.outer(np.zeros(3), np.arange(3.0) * 10)   # rises 10 m per 10 m column eastwards
    >>> horn_slope(z, np.ones((3, 3), bool), (10.0, 10.0))[1, 1]
    np.float64(45.0)
    """
    z = np.asarray(elevation, dtype=np.float64)
    ok = np.asarray(valid, dtype=bool) & np.isfinite(z)
    h, w = z.shape
    pad = np.full((h + 2, w + 2), np.nan)
    pad[1:-1, 1:-1] = np.where(ok, z, np.nan)
    centre = pad[1:-1, 1:-1]

    def nb(dr, dc):
        v = pad[1 + dr:h + 1 + dr, 1 + dc:w + 1 + dc]
        return np.where(np.isfinite(v), v, centre)

    a, b, c = nb(-1, -1), nb(-1, 0), nb(-1, 1)
    d, f = nb(0, -1), nb(0, 1)
    g, hh, i = nb(1, -1), nb(1, 0), nb(1, 1)
    row_m, col_m = (float(s) for s in cell_size)
    dzdx = ((c + 2 * f + i) - (a + 2 * d + g)) / (8.0 * col_m)
    dzdy = ((g + 2 * hh + i) - (a + 2 * b + c)) / (8.0 * row_m)
    out = np.degrees(np.arctan(np.hypot(dzdx, dzdy)))
    out[~ok] = np.nan
    return out


def mean_outgoing_cost(graph, shape):
    """Mean cost of the directed edges out of each node, on the grid; NaN where no node or no edge."""
    if graph.node_rc is None:
        raise InvalidParameterError("layers need a grid graph (graph.node_rc is None)")
    deg = np.diff(graph.indptr)
    mean = np.bincount(graph.tails, weights=graph.cost, minlength=graph.n_nodes) / np.maximum(deg, 1)
    mean[deg == 0] = np.nan
    out = np.full(tuple(shape), np.nan)
    out[graph.node_rc[:, 0], graph.node_rc[:, 1]] = mean
    return out


def visible_counts(visibility, graph, shape):
    """Edges each node sees (its own incident ones included), on the grid; -1 where no node."""
    out = np.full(tuple(shape), NODATA_INT, dtype=np.int64)
    out[graph.node_rc[:, 0], graph.node_rc[:, 1]] = visibility.counts()
    return out


def skipped_layers(m, layers=LAYERS) -> dict:
    """``{name: why}`` of the ``layers`` map ``m`` cannot have: ``visible`` without visibility (or
    when counting every node's view on demand is too costly), ``visible_cells`` without a model."""
    from .summary import full_rows_affordable

    out = {}
    if "visible" in layers and (m.visibility is None or not full_rows_affordable(m)):
        out["visible"] = ("the map has no visibility" if m.visibility is None else
                          "counting every node's view on demand is too costly (store it: build-graph "
                          "--store-visibility always)")
    if "visible_cells" in layers and m.visibility_model is None:
        out["visible_cells"] = "the map has no visibility model (build-graph --visibility gate|los)"
    return out


def layer_arrays(m, layers=LAYERS, progress=False) -> dict:
    """``{name: (array, dtype, nodata)}`` of the ``layers`` of map ``m`` (``visible`` when it can be
    counted, ``visible_cells`` when the map has a visibility model; see :func:`skipped_layers`)."""
    t, g = m.terrain, m.graph
    if g.node_rc is None or tuple(g.grid_shape or t.shape) != tuple(t.shape):
        raise InvalidParameterError("layers need a grid graph of the map's terrain")
    skip = skipped_layers(m, layers)
    out = {"elevation": (np.where(t.valid, t.elevation, np.nan), "float32", NODATA_FLOAT),
           "slope": (horn_slope(t.elevation, t.valid, t.cell_size), "float32", NODATA_FLOAT),
           "cost": (mean_outgoing_cost(g, t.shape), "float32", NODATA_FLOAT)}
    if "visible" in layers and "visible" not in skip:
        out["visible"] = (visible_counts(m.visibility, g, t.shape), "int32", NODATA_INT)
    if "visible_cells" in layers and "visible_cells" not in skip:
        from .coverage import node_grid, visible_cell_counts

        cells = node_grid(m, visible_cell_counts(m, progress=progress), nodata=NODATA_INT)
        out["visible_cells"] = (cells, "int32", NODATA_INT)
    return out


def write_layers(m, folder, *, layers=LAYERS, progress=False) -> list:
    """Write the GeoTIFF layers of map ``m`` into ``folder`` (created if missing), all or none.

    Parameters
    ----------
    m : Map or path
        A map (or map file) whose terrain has an affine transform.
    folder : path
        Output folder; ``<name>.tif`` for each layer.  Made if missing (its
        parent must exist); checked before any layer is computed.
    layers : sequence of str
        Which of :data:`LAYERS`; ``visible`` is skipped when the map has no
        visibility (or its every view is too costly to count on demand),
        ``visible_cells`` when it has no visibility model.
    progress : bool
        A progress bar over the total-viewshed pass of ``visible_cells``.

    Returns
    -------
    list of Path
        The files written.
    """
    from ._io import atomic_paths, check_output_path
    from .map import Map, load_map

    if not isinstance(m, Map):
        m = load_map(m)
    bad = [name for name in layers if name not in LAYERS]
    if bad:
        raise InvalidParameterError(f"unknown layer {bad[0]!r}; choose from {LAYERS}")
    t = m.terrain
    if t.transform is None:
        raise InvalidParameterError("layers need a georeferenced map (an affine transform); this map has none")
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise FileExistsError(f"{folder}: exists and is not a folder")
    if not folder.parent.is_dir():
        raise FileNotFoundError(f"{folder}: parent folder {folder.parent} does not exist")
    skip = skipped_layers(m, layers)
    if folder.exists():  # before the (slow) counting pass, not after it
        for name in (n for n in layers if n not in skip):
            check_output_path(folder / f"{name}.tif")
    arrays = {k: v for k, v in layer_arrays(m, layers, progress).items() if k in layers}
    made = not folder.exists()
    folder.mkdir(exist_ok=True)
    paths = [folder / f"{name}.tif" for name in arrays]
    try:
        for p in paths:
            check_output_path(p)
        with atomic_paths(paths, suffixes=[".tif"] * len(paths)) as tmps:
            for tmp, (name, (arr, dtype, nodata)) in zip(tmps, arrays.items()):
                _write_tif(tmp, arr, dtype, nodata, t, name)
    except BaseException:
        if made:
            for p in folder.iterdir():
                p.unlink()
            folder.rmdir()
        raise
    return paths


def _write_tif(path, arr, dtype, nodata, terrain, name):
    from .georef import write_geotiff

    data = np.where(np.isfinite(arr), arr, nodata).astype(dtype)
    write_geotiff(path, data, terrain.transform, terrain.crs, nodata=nodata, description=name)
