"""``terrainnav preview MAP.npz|DEM [-o visibility.png]``: does this map reward observation?

Draws, without any route, how many edges each node sees, their distribution,
the best vantage points (greedy cover) with what each reveals first, and the
cost surface (see ``docs/previews.md``), and prints the numbers behind them.
A DEM (a file or a URL) is first built into a map in memory.
"""

from __future__ import annotations

import json

import click

from .options import (memory_limit_opt, OneLineCommand, handle_errors, json_opt, looking_options, dem_read_options,
                      check_dem_only)


@click.command(cls=OneLineCommand)
@click.argument("map_path", metavar="MAP.npz|DEM", type=click.Path(dir_okay=False))
@click.option("-o", "--out", "output", type=click.Path(dir_okay=False), default="visibility.png",
              show_default=True, help="Image to write (.png, .pdf or .svg).")
@click.option("--top", "k", type=click.IntRange(1, 12), default=5, show_default=True,
              help="How many vantage points to pick.")
@json_opt
@dem_read_options
@looking_options
@memory_limit_opt
@handle_errors
def command(map_path, output, k, as_json, bbox, bbox_crs, size, looking=None):
    """Visibility summary of MAP.npz, with no route: edges seen per node, best
    vantage points and the cost surface.

    A DEM (a raster file, or a URL such as https://... or s3://...) is built
    into a map first: --size cells a side (default 64), gate visibility,
    walking-time costs, only the --bbox read.
    """
    from ..dem_summary import dem_preview, is_map_file
    from ..summary import format_visibility_preview, visibility_preview

    if is_map_file(map_path):
        check_dem_only(map_path, bbox=bbox, size=size)
        stats = visibility_preview(map_path, output, k=k, looking=looking)
    else:
        stats = dem_preview(map_path, output, size=size, bbox=bbox, bbox_crs=bbox_crs, k=k, looking=looking)
    click.echo(json.dumps(stats, indent=1) if as_json else format_visibility_preview(stats))
