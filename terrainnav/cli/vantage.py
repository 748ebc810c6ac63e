"""``terrainnav vantage MAP.npz --top K -o points.geojson``: where K observers see the most.

Greedy maximum coverage of the map's cells under its visibility model
(:func:`terrainnav.vantage_cover.greedy_cover`): each point is the node whose
viewshed adds the most cells not yet seen.  Writes the points (GeoJSON, with
each one's marginal gain) and ``coverage.tif`` next to them: how many of the
points see each cell (-1 on nodata).  See docs/vantage.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from .options import FiniteFloat, OneLineCommand, handle_errors, memory_limit_opt, output_opt


@click.command("vantage", cls=OneLineCommand)
@click.argument("map_file", metavar="MAP.npz", type=click.Path(dir_okay=False))
@click.option("--top", "k", type=click.IntRange(1, None), default=5, show_default=True,
              help="How many observer points to choose.")
@click.option("--min-separation", type=FiniteFloat(min=0), default=None, metavar="M",
              help="No two points closer than M, in the map's cell-size units (metres on a georeferenced map).")
@click.option("--within", type=click.Path(dir_okay=False), default=None, metavar="GEOJSON",
              help="Choose only nodes inside these polygons (lon/lat; in another CRS with a \"crs\" member; "
                   "or \"coords\": \"xy\" / \"rowcol\").")
@output_opt(help="Points to write (GeoJSON); coverage.tif is written next to it.")
@click.option("--progress/--no-progress", default=True, show_default=True, help="Progress bar on stderr.")
@memory_limit_opt
@handle_errors
def command(map_file, k, min_separation, within, output, progress):
    """Choose K observer points that together see the most cells of MAP.npz."""
    from .._io import atomic_paths, check_output_path, read_json
    from ..coverage import map_model, visible_cell_counts
    from ..georef import write_geotiff
    from ..errors import InvalidParameterError
    from ..map import load_map
    from ..vantage_cover import greedy_cover, within_mask

    out = check_output_path(output)
    tif = out.with_name("coverage.tif")
    if out.resolve() == tif.resolve():
        raise InvalidParameterError(f"{out}: the points file cannot be named coverage.tif (that is the raster)")
    if out.suffix.lower() not in (".geojson", ".json"):
        raise InvalidParameterError(f"{out}: the points are GeoJSON; name the file .geojson or .json")
    check_output_path(tif)  # before the counting pass, not after it
    m = load_map(map_file)
    mask = None
    if within is not None:
        mask = within_mask(m.terrain, m.graph, read_json(within, "--within", InvalidParameterError),
                           src=Path(within).name)
    map_model(m)
    n_cand = m.graph.n_nodes if mask is None else int(mask.sum())
    if k > n_cand:  # refuse before the counting pass
        where = " inside the --within area" if mask is not None else ""
        raise InvalidParameterError(f"--top {k} is more than the {n_cand} nodes of the map{where}")
    counts = visible_cell_counts(m, progress=progress)
    cover = greedy_cover(m, k, min_separation=min_separation, within=mask, counts=counts, progress=progress)
    if len(cover.nodes) < k:
        click.echo(f"warning: only {len(cover.nodes)} point{'s are' if len(cover.nodes) > 1 else ' is'} at least "
                   f"{min_separation:g} apart; {len(cover.nodes)} written", err=True)
    doc = points_geojson(m, cover)
    seen_by = cover.seen_by.copy()
    seen_by[~m.terrain.valid] = -1
    with atomic_paths([out, tif]) as (tmp_out, tmp_tif):
        Path(tmp_out).write_text(json.dumps(doc, indent=1) + "\n")
        t = m.terrain
        write_geotiff(tmp_tif, seen_by, t.transform or (1.0, 0.0, 0.0, 0.0, 1.0, 0.0), t.crs, nodata=-1,
                      description="vantage points seeing the cell")
    valid = int(m.terrain.valid.sum())
    n = len(cover.nodes)
    click.echo(f"{n} vantage point{'s see' if n > 1 else ' sees'} {cover.covered} of {valid} cells "
               f"({100 * cover.covered / max(1, valid):.1f}%); wrote {out} and {tif}")
    for i, f in enumerate(doc["features"], 1):
        p = f["properties"]
        click.echo(f"  {i}. row {p['row']} col {p['col']}: +{p['gain']} cells (sees {p['visible_cells']})")


def points_geojson(m, cover) -> dict:
    """The picks as a GeoJSON FeatureCollection of Points (lon/lat when georeferenced, else row/col)."""
    t = m.terrain
    rc = m.graph.node_rc
    nodes = list(cover.nodes)
    rows, cols = rc[nodes, 0], rc[nodes, 1]
    georef = t.transform is not None and t.crs is not None
    if georef:
        from ..georef import cell_lonlat

        lon, lat = cell_lonlat(t, rows, cols)
    feats = []
    total = 0
    for i, v in enumerate(nodes):
        total += cover.gains[i]
        r, c = int(rows[i]), int(cols[i])
        pos = [float(lon[i]), float(lat[i])] if georef else [r + 0.5, c + 0.5]
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": pos},
                      "properties": {"rank": i + 1, "node": int(v), "row": r, "col": c,
                                     "elevation_m": float(t.elevation[r, c]), "gain": int(cover.gains[i]),
                                     "visible_cells": int(cover.counts[i]), "covered_cells": int(total)}})
    doc = {"type": "FeatureCollection", "features": feats,
           "properties": {"visibility_model": m.visibility_model.to_dict(), "method": "greedy max coverage (lazy)",
                          "valid_cells": int(t.valid.sum())}}
    if not georef:
        doc["coords"] = "rowcol"
    return doc
