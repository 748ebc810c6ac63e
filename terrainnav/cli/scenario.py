"""``terrainnav scenario MAP.npz --start … [--via …] --goal … (--obstacles F.geojson | --auto-obstacles K) --p P -o S.json``.

Obstacles come from

- ``--obstacles FILE.geojson``: each Polygon / MultiPolygon feature is one
  obstacle removing every edge whose two end cells (centres) lie inside it.
  Positions are lon/lat (RFC 7946) unless the FeatureCollection carries a
  top-level ``"coords"`` member: ``"xy"`` (map CRS) or ``"rowcol"``
  (positions are ``[row, col]`` in cells, for maps without georeferencing).
  A feature's ``properties.p`` overrides ``--p``.
- ``--auto-obstacles K``: K ovals centred at ``i / (K + 1)`` (i = 1..K) of
  the unblocked shortest path (with ``--via``, the shortest tour in the order
  ``--order`` picks with nothing blocked; no oval covers a stop), long axis
  across the path's local direction, radii ``--radii A,B`` cells (default 5,3
  scaled by the grid size / 64), as the paper's natural-terrain experiment
  places ovals on the shortest path.

``--via POINT`` (repeatable) adds waypoints, visited in that order between
start and goal; ``--order best`` (or ``best-2opt``) reorders them by expected
tour cost on the blockage prior.  The order is printed and saved (the
``waypoints`` list, and how it was chosen in ``meta.order``); see
``docs/waypoints.md``.

The scenario file (version 2, ``docs/formats.md``) references ``MAP.npz`` by
path (relative when the map lies in the scenario's folder or below) and the
sha256 of its bytes, and holds only start, goal, waypoints and obstacles; the
commands that read it load the map and refuse it if the map has moved or
changed since.
"""

from __future__ import annotations

from pathlib import Path

import click

from .options import memory_limit_opt, PROBABILITY, CLIError, Numbers, OneLineCommand, goal_opt, handle_errors, output_opt, point_mode_options, start_opt, via_opt, order_opt


@click.command("scenario", cls=OneLineCommand)
@click.argument("map_file", metavar="MAP.npz", type=click.Path(dir_okay=False))
@start_opt()
@goal_opt()
@via_opt
@order_opt
@point_mode_options
@click.option("--obstacles", type=click.Path(dir_okay=False), help="GeoJSON polygons, one obstacle each.")
@click.option("--auto-obstacles", "auto", type=click.IntRange(1, 1000),
              help="K ovals along the shortest path (or tour, with --via).")
@click.option("--radii", type=Numbers(2, "A,B", min=0, min_open=True),
              help="Oval radii A,B in cells for --auto-obstacles (default 5,3 x size/64).")
@click.option("--p", "p", type=PROBABILITY, default=0.5, show_default=True,
              help="Blockage probability of each obstacle.")
@click.option("--name", default="", help="Scenario name.")
@output_opt(help="Scenario JSON to write.")
@memory_limit_opt
@handle_errors
def command(map_file, start, goal, via, order, point_mode, obstacles, auto, radii, p, name, output):
    """Make a scenario JSON from a map: start, waypoints, goal and uncertain obstacles.

    The file references MAP.npz (path and sha256): move the two together."""
    from ..scenario import check_scenario_path
    from ..sources import scenario_from_map, tour_line

    check_scenario_path(output)
    if obstacles is None and auto is None:
        raise CLIError("give --obstacles FILE.geojson or --auto-obstacles K")
    s = scenario_from_map(map_file, start, goal, point_mode=point_mode or "rowcol", polygons=obstacles,
                          ovals=auto, radii=radii, p=p, name=name or Path(map_file).stem, via=via, order=order)
    s.save(output)
    rc = s.graph.node_rc
    click.echo(f"wrote {output}: {s.graph.n_nodes} nodes, {s.graph.n_edges} edges, start node {s.start} "
               f"(row {rc[s.start, 0]}, col {rc[s.start, 1]}), goal node {s.goal} (row {rc[s.goal, 0]}, "
               f"col {rc[s.goal, 1]}), {s.n_obstacles} obstacles "
               f"({', '.join(str(len(o.edges)) for o in s.obstacles)} edges), p = {p:g}")
    if s.waypoints:
        click.echo(tour_line(s))
