"""``terrainnav preview MAP.npz [-o visibility.png]``: does this map reward observation?

Draws, without any route, how many edges each node sees, their distribution,
the best vantage points (greedy cover) with what each reveals first, and the
cost surface (see ``docs/previews.md``), and prints the numbers behind them.
"""

from __future__ import annotations

import json

import click

from .options import OneLineCommand, handle_errors, json_opt


@click.command(cls=OneLineCommand)
@click.argument("map_path", metavar="MAP.npz", type=click.Path(dir_okay=False))
@click.option("-o", "--out", "output", type=click.Path(dir_okay=False), default="visibility.png",
              show_default=True, help="Image to write (.png, .pdf or .svg).")
@click.option("--top", "k", type=click.IntRange(1, 12), default=5, show_default=True,
              help="How many vantage points to pick.")
@json_opt
@handle_errors
def command(map_path, output, k, as_json):
    """Visibility summary of MAP.npz, with no route: edges seen per node, best
    vantage points and the cost surface."""
    from pathlib import Path

    from .. import plot
    from .._io import check_output_path
    from ..map import load_map

    check_output_path(output)  # fail before the (slower) drawing
    m = load_map(map_path)
    plot.use_file_backend()
    stats = plot.visibility_stats(m.visibility, m.graph, k) if m.visibility is not None else None
    axes = plot.plot_visibility_summary(m, k=k, title=f"{Path(map_path).name}: visibility summary")
    try:
        plot.save_preview(output, axes[0])
    finally:
        plot.close(axes[0])
    _add_places(m, stats)
    if as_json:
        click.echo(json.dumps({"map": str(map_path), "image": str(output), **stats}, indent=1))
        return
    click.echo(f"wrote {output}")
    click.echo(f"edges seen per node beyond its own: median {stats['far_median']:g}, "
               f"90% {stats['far_p90']:g}, 99% {stats['far_p99']:g}, max {stats['far_max']}")
    click.echo(f"best 1% of nodes see {stats['top1_over_median']:.1f}x the median; "
               f"{len(stats['vantage'])} vantage points see {100 * stats['coverage_k']:.0f}% of all edges")
    for i, p in enumerate(stats["places"]):
        where = f"row {p['row']}, col {p['col']}"
        if p.get("lon") is not None:
            where += f", lon {p['lon']:.6f}, lat {p['lat']:.6f}"
        click.echo(f"  V{i + 1}: node {p['node']} ({where}) sees {p['sees']} edges, {p['new']} new")


def _add_places(m, stats):
    """Row/col (and lon/lat when georeferenced) of each vantage point, into ``stats['places']``."""
    g, t = m.graph, m.terrain
    nodes = [v for v, _, _ in stats["vantage"]]
    places = [{"node": v, "new": new, "sees": tot, "row": int(g.node_rc[v, 0]), "col": int(g.node_rc[v, 1])}
              for v, new, tot in stats["vantage"]]
    if nodes and t.transform is not None and t.crs:
        from ..georef import cell_lonlat

        lon, lat = cell_lonlat(t, g.node_rc[nodes, 0], g.node_rc[nodes, 1])
        for p, a, b in zip(places, lon, lat):
            p["lon"], p["lat"] = float(a), float(b)
    stats["places"] = places
