"""The ``terrainnav`` command group.

Commands are registered statically below and imported only when used, so
``terrainnav --help`` stays fast.  Each lives in its own module exposing a
click command named ``command``.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import sys

import click

from .. import __version__
from .options import usage_error

# command name -> module under terrainnav.cli
COMMANDS = {
    "build-graph": "build_graph",
    "fetch-dem": "fetch_dem",
    "info": "info",
    "plan": "plan",
    "preview": "preview",
    "layers": "layers",
    "scenario": "scenario",
    "export-scenario": "export_scenario",
    "simulate": "simulate",
    "experiment": "experiment",
    "tune-lambda": "tune_lambda",
    "vantage": "vantage",
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use, and whose usage errors
    (an unknown command, or a bad option of any command) are one line, exit code 2."""

    def parse_args(self, ctx, args):
        with _one_line_usage(ctx):
            return super().parse_args(ctx, args)

    def resolve_command(self, ctx, args):
        with _one_line_usage(ctx):
            return super().resolve_command(ctx, args)

    def invoke(self, ctx):
        with _one_line_usage(ctx):
            return super().invoke(ctx)

    def list_commands(self, ctx):
        return [name for name in COMMANDS if importlib.util.find_spec(f"terrainnav.cli.{COMMANDS[name]}")]

    def get_command(self, ctx, name):
        mod = COMMANDS.get(name)
        if mod is None or importlib.util.find_spec(f"terrainnav.cli.{mod}") is None:
            return None
        return importlib.import_module(f"terrainnav.cli.{mod}").command


@contextlib.contextmanager
def _one_line_usage(ctx):
    try:
        yield
    except click.exceptions.NoArgsIsHelpError:
        raise
    except click.UsageError as err:
        raise usage_error(ctx, err) from err


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("-v", "--verbose", count=True, help="More log output on stderr (repeatable).")
@click.option("-q", "--quiet", is_flag=True, help="Only errors on stderr.")
@click.version_option(__version__, prog_name="terrainnav")
@click.pass_context
def cli(ctx, verbose, quiet):
    """Plan routes over real terrain with uncertain blockages and heterogeneous visibility."""
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    logging.basicConfig(level=level, format="terrainnav: %(message)s")
    asking_help = any(a in ("-h", "--help") for a in sys.argv[1:])
    if ctx.invoked_subcommand and not quiet and not asking_help:
        from ..progress import compile_notice

        compile_notice()


def main():  # pragma: no cover - console entry point alias
    cli(prog_name="terrainnav")


if __name__ == "__main__":  # python -m terrainnav.cli.main
    main()
