"""``terrainnav export-scenario plateau|procedural|terrain -o SCENARIO.json``.

Writes one of the paper's environments as scenario JSON (docs/formats.md), so
``terrainnav simulate`` and other tools run exactly the same map.
"""

from __future__ import annotations

import click

from .options import handle_errors, output_opt, seed_opt


def _oval(ctx, param, values):
    out = []
    for v in values:
        try:
            r, c, a, b = (float(x) for x in v.split(","))
        except ValueError:
            raise click.BadParameter(f"{v!r} must be ROW,COL,A,B (centre cell and the two radii in cells)") from None
        out.append((int(r), int(c), a, b))
    return out


@click.command("export-scenario")
@click.argument("env", type=click.Choice(["plateau", "procedural", "terrain"]))
@output_opt(help="Scenario JSON to write.")
@click.option("--p", "p", type=click.FloatRange(0, 1), default=None,
              help="Blockage probability of every obstacle (default: 0.5; procedural: the category's).")
@click.option("--chokepoints", type=click.IntRange(min=0), default=18, show_default=True,
              help="plateau: number of chokepoint edges (highest edge utility).")
@click.option("--category", type=click.Choice(["standard", "dense", "lowblock", "six"]), default="standard",
              show_default=True, help="procedural: map category.")
@click.option("--size", type=click.IntRange(min=4), default=None,
              help="procedural: 12, 14 or 16 (default 12; six: 16); terrain: grid size (default 64).")
@seed_opt
@click.option("--dem", type=click.Path(dir_okay=False, exists=True), default=None,
              help="terrain: the DEM GeoTIFF (default data/jacksboro.tif).")
@click.option("--max-range", type=click.FloatRange(min=0, min_open=True), default=30.0, show_default=True,
              help="terrain: gate visibility range in cells.")
@click.option("--obstacle", "obstacles", multiple=True, callback=_oval, metavar="ROW,COL,A,B",
              help="terrain: an oval obstacle (repeat; replaces the three automatic ones).")
@handle_errors
def command(env, output, p, chokepoints, category, size, seed, dem, max_range, obstacles):
    """Write environment ENV as scenario JSON."""
    import numpy as np

    from .. import envs

    if env == "plateau":
        scen = envs.plateau_map(0.5 if p is None else p, chokepoints, utility_seed=seed)
    elif env == "procedural":
        size = size or (16 if category == "six" else 12)
        scen = envs.procedural_map(category, size, rng=np.random.default_rng(seed), p=p)
    else:
        scen = envs.natural_terrain(dem, size=size or 64, p=0.5 if p is None else p, max_range=max_range,
                                    obstacles=obstacles or None, utility_seed=seed)
    scen.save(output)
    g = scen.graph
    extra = f", {scen.meta['draws']} draw(s)" if "draws" in scen.meta else ""
    click.echo(f"{output}: {scen.name}, {g.n_nodes} nodes, {g.n_edges} edges, "
               f"{scen.n_obstacles} obstacles (p = {scen.probabilities.max() if scen.n_obstacles else 0:g}){extra}")
