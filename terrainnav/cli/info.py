"""``terrainnav info MAP.npz|DEM [--json]``: what a map file, or a DEM (a file or a URL), holds."""

from __future__ import annotations

import json

import click

from .options import (memory_limit_opt, OneLineCommand, handle_errors, json_opt, looking_options, dem_read_options,
                      check_dem_only)

@click.command("info", cls=OneLineCommand)
@click.argument("map_file", metavar="MAP.npz|DEM")
@json_opt
@dem_read_options
@looking_options
@memory_limit_opt
@handle_errors
def command(map_file, as_json, bbox, bbox_crs, size, looking=None):
    """Summarise a map file: grid, graph, costs, georeferencing, visibility.

    A DEM (a raster file, or a URL such as https://... or s3://...) is
    described instead: cells, CRS, bounds, tiles and overviews, and with
    --bbox / --size the window and overview level a read of them would use.
    """
    from ..dem_summary import dem_info, format_dem_info, is_map_file

    if is_map_file(map_file):
        check_dem_only(map_file, bbox=bbox, size=size)
        from ..summary import format_map_info, map_info

        s = map_info(map_file, looking=looking)
        click.echo(json.dumps(s, indent=2) if as_json else format_map_info(s))
        return
    check_dem_only(map_file, looking=looking)
    s = dem_info(map_file, bbox=bbox, bbox_crs=bbox_crs, size=size)
    click.echo(json.dumps(s, indent=2) if as_json else format_dem_info(s))
