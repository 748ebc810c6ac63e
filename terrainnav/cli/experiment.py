"""``terrainnav experiment NAME --out DIR``: reproduce one table of the paper."""

from __future__ import annotations

import click

from ..experiments import EXPERIMENTS
from .options import memory_limit_opt, TRIALS, OneLineCommand, handle_errors, jobs_opt, seed_opt


@click.command("experiment", cls=OneLineCommand)
@click.argument("name", type=click.Choice(list(EXPERIMENTS)))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Folder for table.md, table.csv, trials.csv, figures and run.json (created).")
@click.option("--quick", is_flag=True, help="A reduced run (seconds), for tests and smoke checks.")
@seed_opt
@jobs_opt
@click.option("--dask", "dask_address", metavar="ADDRESS", default=None,
              help="Run the trials on a Dask cluster (scheduler address, e.g. tcp://host:8786); "
                   "results are identical to a local run with the same seed.")
@click.option("--preset", type=click.Choice(["paper", "code"]), default="paper", show_default=True,
              help="Method choices: the paper's text as written, or its authors' code.")
@click.option("--trials", type=TRIALS, default=None,
              help="Realisations per configuration (default: the paper's; smaller with --quick).")
@click.option("--no-progress", is_flag=True, help="No progress bar on stderr.")
@memory_limit_opt
@handle_errors
def command(name, out_dir, quick, seed, jobs, dask_address, preset, trials, no_progress):
    """Run experiment NAME (plateau = Table I, procedural = Table II + Fig. 5,
    terrain = Table III + Fig. 4, ablation = Table IV, rpp-scaling, waypoints = tours through
    waypoints against their legs flown separately, baselines = every agent against the optimum,
    SP under both tie rules, HOP and ORO) into --out."""
    from ..experiments import run

    kwargs = {"quick": quick, "seed": seed, "jobs": jobs, "progress": not no_progress, "dask": dask_address}
    if preset != "paper":
        kwargs["preset"] = preset
    if trials is not None:
        kwargs["trials"] = trials
    info = run(name, out_dir, **kwargs)
    table = click.format_filename(f"{out_dir}/table.md")
    click.echo(open(table, encoding="utf-8").read().rstrip())
    click.echo(f"\n{name}: wrote {out_dir} in {info.get('wall_time_s', float('nan')):.1f} s", err=True)
