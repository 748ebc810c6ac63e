"""``terrainnav plan MAP.npz|SCENARIO.json --start … --goal … --lambda L [--truth-seed S]``.

Prints the reward agent's intended route from the start (its first plan:
``argmax lam * R_obs - cost`` over a sampled tree), its cost, its observation
reward, the shortest path's cost for comparison, and the vantage points on
the route: nodes whose view adds utility from edges they do not touch.  With
obstacles (``--obstacles``/``--auto-obstacles`` on a map, or a scenario's own)
and ``--truth-seed S`` it draws the true blockages from the obstacle
probabilities with seed ``S``, flies the mission and prints the realised cost,
the replans and the vantage points visited.

``--via POINT`` (repeatable) plans a tour through waypoints, in the order
given or, with ``--order best``, in the order of least expected tour cost;
the report lists the order, each leg's cost and the step at which each
waypoint was reached (``docs/waypoints.md``).
"""

from __future__ import annotations

import json

import click

from .options import Length, memory_limit_opt, PROBABILITY, SEED, LambdaOrAuto, Numbers, OneLineCommand, goal_opt, handle_errors, json_opt, \
    point_mode_options, seed_opt, start_opt, via_opt, order_opt


@click.command("plan", cls=OneLineCommand)
@click.argument("source", metavar="MAP.npz|SCENARIO.json", type=click.Path(dir_okay=False))
@start_opt(required=False)
@goal_opt(required=False)
@via_opt
@order_opt
@point_mode_options
@click.option("--lambda", "lam", type=LambdaOrAuto(), default=3.0, show_default=True,
              help="Weight of the observation reward (0 = shortest path); 'auto' tunes it first "
                   "(terrainnav.tuning) on the obstacles and their p.")
@click.option("--obstacles", type=click.Path(dir_okay=False), help="GeoJSON polygons, one obstacle each (maps).")
@click.option("--auto-obstacles", "auto", type=click.IntRange(1, 1000),
              help="K ovals along the shortest path, or tour with --via (maps).")
@click.option("--radii", type=Numbers(2, "A,B", min=0, min_open=True),
              help="Oval radii A,B in cells for --auto-obstacles.")
@click.option("--p", "p", type=PROBABILITY, default=0.5, show_default=True,
              help="Blockage probability of each obstacle (maps).")
@click.option("--truth-seed", type=SEED, help="Draw the true blockages with this seed and fly the mission.")
@click.option("--n", "n", type=click.IntRange(1, 1000), default=4, show_default=True, help="Virtual obstacles per tree node.")
@click.option("--r", "r", type=click.IntRange(1, 1000), default=4, show_default=True, help="Tree depth.")
@click.option("--m", "m", type=Length(), default=None, metavar="HOPS|Nm",
              help="Virtual obstacle radius: hops, or metres as e.g. 300m [default: max(H, W)/64 hops, "
                   "1 on a 64x64 map].")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Phase lines on stderr for slow steps.")
@click.option("--preset", type=click.Choice(["paper", "code"]), default="paper", show_default=True,
              help="Sampling/utility choices of the paper or of its authors' code.")
@click.option("--max-paths", type=click.IntRange(1, 10**9), default=100_000, show_default=True, help="Tree-size limit.")
@click.option("--utility", type=click.Choice(["leg", "tour"]), default="leg", show_default=True,
              help="On a tour (--via): the utility that prices a view, from one tree to the next stop at each leg "
                   "(the paper's method, leg by leg) or from trees over every remaining leg, summed.")
@click.option("--preview", type=click.Path(dir_okay=False), metavar="PNG",
              help="Write a mission preview image (.png, .pdf or .svg; see docs/previews.md).")
@click.option("--geojson", type=click.Path(dir_okay=False), metavar="FILE",
              help="Write the route (walked if flown, else intended) as GeoJSON, WGS 84 lon/lat.")
@click.option("--gpx", type=click.Path(dir_okay=False), metavar="FILE",
              help="Write the route as a GPX 1.1 track (a segment per leg of a tour) with start, goal, --via and "
                   "vantage waypoints.")
@click.option("--kml", type=click.Path(dir_okay=False), metavar="FILE",
              help="Write the route, its waypoints, the obstacles and the vantage viewsheds as KML for Google Earth.")
@click.option("--verbose", is_flag=True, help="Also print every node of the routes and the observation gains.")
@seed_opt
@json_opt
@memory_limit_opt
@handle_errors
def command(source, start, goal, via, order, point_mode, lam, obstacles, auto, radii, p, truth_seed, n, r, m, progress,
            preset, max_paths, seed, as_json, verbose=False, preview=None, geojson=None, gpx=None, kml=None,
            utility="leg"):
    """Plan a route that trades walking for views; optionally fly it on drawn blockages."""
    from ..route import format_route, plan_route

    res = plan_route(source, start=start, goal=goal, via=via, order=order, point_mode=point_mode or "rowcol",
                     polygons=obstacles, ovals=auto, radii=radii, p=p, name="", lam=lam, truth_seed=truth_seed, seed=seed,
                     agent_options=dict(n=n, r=r, m=m, preset=preset, max_paths=max_paths, utility=utility),
                     preview=preview, geojson=geojson, gpx=gpx, kml=kml, progress=progress)
    if as_json:
        click.echo(json.dumps(res.report, indent=1))
        return
    if res.note is not None:
        click.echo(res.note)
    click.echo(format_route(res.report, verbose=verbose))
    for w in res.outputs:
        click.echo(f"wrote {w}")
