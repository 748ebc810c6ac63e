"""Options and error handling shared by the commands (rasterio ``options.py`` style)."""

from __future__ import annotations

import functools

import click

from ..errors import TerrainNavError


class CLIError(click.ClickException):
    """A one-line error on stderr, exit code 2 (DESIGN: bad input)."""

    exit_code = 2

    def format_message(self):
        return self.message


def handle_errors(fn):
    """Turn library errors (and OSError on user files) into ``CLIError``, cause kept."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except click.ClickException:
            raise
        except (TerrainNavError, ValueError, OSError, LookupError) as err:
            raise CLIError(str(err)) from err

    return wrapper


seed_opt = click.option("--seed", type=int, default=0, show_default=True,
                        help="Seed of every random draw; the same seed gives the same output bit for bit.")
json_opt = click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
jobs_opt = click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
                        help="Local worker processes (results do not depend on it).")


def output_opt(required=True, help="Output file."):
    return click.option("-o", "--out", "output", type=click.Path(dir_okay=False), required=required, help=help)
