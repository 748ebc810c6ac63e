"""``terrainnav build-graph DEM -o MAP.npz``: DEM -> terrain -> graph (-> visibility) -> map file."""

from __future__ import annotations

import math
import warnings

import click

from .. import __version__
from .options import CLIError, OneLineCommand, handle_errors, one_line, output_opt


def visibility_available() -> bool:
    """True once :func:`terrainnav.visibility.build` exists."""
    from .. import visibility

    return callable(getattr(visibility, "build", None))


def _height_range(text):
    if text.strip().lower() in ("none", "metres", "meters", "m"):
        return None
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise CLIError(f"--height-range must be LO,HI (e.g. 0,10) or 'none', got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise CLIError(f"--height-range must be two finite numbers LO < HI, got {text!r}")
    return lo, hi


@click.command("build-graph", cls=OneLineCommand)
@click.argument("dem", metavar="DEM")
@output_opt(help="Map file to write (.npz); written to a temporary file and renamed.")
@click.option("--size", type=int, default=None, metavar="N",
              help="Resample to N x N cells (a non-square DEM is first cropped to its centred square); "
                   "default: full resolution.")
@click.option("--connectivity", type=click.Choice(["4", "8"]), default="4", show_default=True,
              help="Grid neighbours: 4 (rook) or 8 (queen; diagonal costs x sqrt 2).")
@click.option("--band", type=int, default=1, show_default=True, help="Raster band (from 1).")
@click.option("--cost", type=click.Choice(["slope", "slope-printed"]), default="slope", show_default=True,
              help="Edge cost: 1 + 2 dh (dh + 0.5) (paper's intent), or the paper's printed (dh - 0.5).")
@click.option("--resampling", type=click.Choice(["average", "nearest"]), default="average", show_default=True,
              help="How --size resamples (average: mean of the valid cells only).")
@click.option("--height-range", "height_range", default="0,10", show_default=True, metavar="LO,HI|none",
              help="Normalise heights onto this range (the paper's 0,10); 'none' keeps metres.")
@click.option("--visibility", "vis_model", type=click.Choice(["none", "gate", "los"]), default=None,
              help="Visibility model stored in the map: gate (the paper's), los (line of sight) or none "
                   "[default: gate].")
@click.option("--observer-height", type=float, default=0.0, show_default=True, metavar="M",
              help="Observer eye height above the ground, metres.")
@click.option("--max-range", type=float, default=None, metavar="R",
              help="Visibility radius, in cells unless --range-units m (default: unlimited).")
@click.option("--range-units", type=click.Choice(["cells", "m"]), default="cells", show_default=True,
              help="Units of --max-range: grid cells or metres (via the map's cell size).")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Progress bar on stderr while computing visibility.")
@handle_errors
def command(dem, output, size, connectivity, band, cost, resampling, height_range, vis_model,
            observer_height, max_range, range_units, progress):
    """Build the graph (and visibility) of DEM and write it to a map file.

    \b
    Example:
      terrainnav build-graph data/jacksboro.tif --size 64 -o jacksboro.npz
    """
    from .._io import check_output_path
    from ..dem import load_dem
    from ..graph import grid_graph
    from ..map import Map, save_map

    check_output_path(output)  # fail before any work
    hr = _height_range(height_range)
    if vis_model is None:
        vis_model = "gate" if visibility_available() else "none"
    if vis_model != "none" and not visibility_available():
        raise CLIError(f"--visibility {vis_model}: visibility models are not available in this build; "
                       f"use --visibility none")
    if observer_height is not None and not (math.isfinite(observer_height) and observer_height >= 0):
        raise CLIError(f"--observer-height must be a finite number >= 0, got {observer_height}")
    if max_range is not None and not (math.isfinite(max_range) and max_range > 0):
        raise CLIError(f"--max-range must be a finite number > 0 ({range_units}), got {max_range}")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        terrain = load_dem(dem, band=band, size=size, resampling=resampling, height_range=hr)
    for w in caught:  # one line each on stderr, not Python's two-line warning format
        click.echo(f"warning: {one_line(w.message)}", err=True)
    graph = grid_graph(terrain, int(connectivity), cost=cost)
    if graph.n_edges == 0:
        raise CLIError(f"{dem}: no two valid cells are neighbours, so the graph has no edge")
    vis = None
    if vis_model != "none":
        from ..visibility import build

        kw = {} if range_units == "cells" else {"range_units": range_units}
        vis = build(terrain, graph, model=vis_model, observer_height=observer_height,
                    max_range=max_range, progress=progress, **kw)
        if vis.is_lazy:
            est = vis.meta.get("estimated_bytes")
            need = f" (~{est / 2**30:.1f} GiB)" if est else ""
            raise CLIError(f"{dem}: the visibility matrix is too large to store{need}; use --size, "
                           f"--max-range or --visibility none")
    meta = {"created_by": f"terrainnav {__version__} build-graph", "dem": str(dem), "band": band,
            "size": size, "connectivity": int(connectivity), "cost": cost, "resampling": resampling,
            "visibility": None if vis is None else vis_model,
            "observer_height": observer_height if vis is not None else None,
            "max_range": max_range if vis is not None else None,
            "range_units": range_units if vis is not None else None}
    save_map(Map(terrain, graph, vis, meta), output)
    h, w = terrain.shape
    extra = "" if vis is None else f", visibility {vis_model}"
    click.echo(f"wrote {output}: {h}x{w} grid, {graph.n_nodes} nodes, {graph.n_edges} edges "
               f"({connectivity}-connected, cost {cost}){extra}")
