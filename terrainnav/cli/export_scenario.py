"""``terrainnav export-scenario plateau|procedural|terrain -o SCENARIO.json``.

Writes one of the paper's environments as scenario JSON (docs/formats.md), so
``terrainnav simulate`` and other tools run exactly the same map.
"""

from __future__ import annotations

import click

from .options import PROBABILITY, FiniteFloat, Numbers, OneLineCommand, handle_errors, output_opt, seed_opt


@click.command("export-scenario", cls=OneLineCommand)
@click.argument("env", type=click.Choice(["plateau", "procedural", "terrain"]))
@output_opt(help="Scenario JSON to write.")
@click.option("--p", "p", type=PROBABILITY, default=None,
              help="Blockage probability of every obstacle (default: 0.5; procedural: the category's).")
@click.option("--chokepoints", type=click.IntRange(0, 10_000), default=18, show_default=True,
              help="plateau: number of chokepoint edges (highest edge utility).")
@click.option("--category", type=click.Choice(["standard", "dense", "lowblock", "six"]), default="standard",
              show_default=True, help="procedural: map category.")
@click.option("--size", type=click.IntRange(4, 100_000), default=None,
              help="procedural: 12, 14 or 16 (default 12; six: 16); terrain: grid size (default 64).")
@seed_opt
@click.option("--dem", metavar="DEM|URL", default=None,
              help="terrain: the DEM, a file or a URL (https://..., s3://...; default data/jacksboro.tif).")
@click.option("--max-range", type=FiniteFloat(min=0, min_open=True), default=30.0, show_default=True,
              help="terrain: gate visibility range in cells.")
@click.option("--obstacle", "obstacles", multiple=True, type=Numbers(4, "ROW,COL,A,B", ints=(0, 1)),
              help="terrain: an oval obstacle (repeat; replaces the three automatic ones).")
@handle_errors
def command(env, output, p, chokepoints, category, size, seed, dem, max_range, obstacles):
    """Write environment ENV as scenario JSON."""
    from ..envs import environment
    from ..scenario import check_scenario_path

    check_scenario_path(output)  # before the (slower) environment
    scen = environment(env, p=p, chokepoints=chokepoints, category=category, size=size, seed=seed, dem=dem,
                       max_range=max_range, obstacles=list(obstacles))
    scen.save(output)
    g = scen.graph
    extra = f", {scen.meta['draws']} draw(s)" if "draws" in scen.meta else ""
    click.echo(f"{output}: {scen.name}, {g.n_nodes} nodes, {g.n_edges} edges, "
               f"{scen.n_obstacles} obstacles (p = {scen.probabilities.max() if scen.n_obstacles else 0:g}){extra}")
