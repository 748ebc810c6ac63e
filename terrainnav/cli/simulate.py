"""``terrainnav simulate SCENARIO --agents sp,lambda=1,lambda=3 --trials N --seed S --out TRIALS.csv``.

Every agent runs on the same realisations (drawn from the obstacle
probabilities with ``--seed``, or read from ``--realizations``); the trials
CSV names each agent exactly as on the command line.  A summary table
(means over connected runs; cut-off runs counted) goes to stdout.
"""

from __future__ import annotations

import json
import sys

import click

from .options import memory_limit_opt, TRIALS, OneLineCommand, handle_errors, jobs_opt, json_opt, output_opt, seed_opt


@click.command("simulate", cls=OneLineCommand)
@click.argument("scenario_file", metavar="SCENARIO.json", type=click.Path(dir_okay=False))
@click.option("--agents", default="sp,lambda=3", show_default=True,
              help="Comma-separated agents: sp, lambda=L (options after colons, e.g. lambda=3:preset=code), rpp, optimal; "
                   "lambda=auto tunes L first (terrainnav.tuning).")
@click.option("--trials", type=TRIALS, help="Number of trials (default: all --realizations).")
@seed_opt
@click.option("--realizations", type=click.Path(dir_okay=False),
              help="JSON list of trials, each the list of blocked obstacle indices.")
@jobs_opt
@click.option("--max-steps", type=click.IntRange(1, 10**9), help="Per-mission step limit.")
@click.option("--progress/--no-progress", default=None, help="Progress bar (default: when stderr is a terminal).")
@output_opt(help="Trials CSV to write.")
@json_opt
@memory_limit_opt
@handle_errors
def command(scenario_file, agents, trials, seed, realizations, jobs, max_steps, progress, output, as_json):
    """Run agents on many realisations of a scenario; write the trials CSV and print a summary."""
    from ..records import format_summary
    from ..simulate_files import simulate_to_csv

    if progress is None:
        progress = sys.stderr.isatty()
    run = simulate_to_csv(scenario_file, agents, output, trials=trials, seed=seed, realizations=realizations,
                          jobs=jobs, progress=progress, max_steps=max_steps)
    for note in run.notes:
        click.echo(note, err=as_json)
    if as_json:
        click.echo(json.dumps({"trials_csv": str(output), "summary": run.summary}, indent=1))
    else:
        n = len(run.records) // len(run.specs)
        click.echo(f"{n} trials x {len(run.specs)} agents on {scenario_file} (seed {seed}) -> {output}")
        click.echo(format_summary(run.summary))
