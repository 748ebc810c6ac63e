"""``terrainnav layers MAP.npz -o DIR``: GeoTIFF layers of a map for GIS (elevation, slope, cost, visible,
visible_cells)."""

from __future__ import annotations

import click

from .options import OneLineCommand, handle_errors, memory_limit_opt


@click.command("layers", cls=OneLineCommand)
@click.argument("map_file", metavar="MAP.npz", type=click.Path(dir_okay=False))
@click.option("-o", "--out", "out", required=True, type=click.Path(file_okay=False), metavar="DIR",
              help="Folder for elevation.tif, slope.tif, cost.tif, visible.tif and visible_cells.tif "
                   "(made if missing; its parent must exist).")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Progress bar of the visible_cells pass on stderr.")
@memory_limit_opt
@handle_errors
def command(map_file, out, progress):
    """Write GeoTIFFs on the map's grid and CRS: elevation (m), slope (degrees, Horn), mean step cost, edges
    seen, cells seen (the exact total viewshed, when the map has a visibility model).

    \b
    Example:
      terrainnav layers out/jacksboro64.npz -o out/layers
    """
    from ..layers import skipped_layers, write_layers
    from ..map import load_map

    m = load_map(map_file)
    for p in write_layers(m, out, progress=progress):
        click.echo(f"wrote {p}")
    for name, why in skipped_layers(m).items():
        click.echo(f"note: no {name}.tif: {why}", err=True)
