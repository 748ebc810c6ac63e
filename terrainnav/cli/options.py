"""Options and error handling shared by the commands (rasterio ``options.py`` style).

The start/goal point syntax the planning commands take is read by
:mod:`terrainnav.points`.
"""

from __future__ import annotations

import functools
import math
import warnings

import click

from ..errors import TerrainNavError


#: Longest message of a one-line error (click prints it after "Error: ").
MAX_MESSAGE = 300 - len("Error: ")


class CLIError(click.ClickException):
    """A one-line error on stderr, exit code 2: bad input, named."""

    exit_code = 2

    def format_message(self):
        return self.message


def one_line(err, limit=MAX_MESSAGE) -> str:
    """``str(err)`` folded onto one line (GDAL and numpy messages can span several)
    and cut to ``limit`` characters."""
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _echo_warning(message, category, filename, lineno, file=None, line=None):
    click.echo(f"warning: {one_line(message, MAX_MESSAGE)}", err=True)


def handle_errors(fn):
    """Run a command: the project's errors (and OSError on user files) become a
    one-line ``CLIError`` (cause kept), warnings one ``warning: ...`` line each on
    stderr.  Anything else -- a plain ``ValueError`` included -- is a bug and
    surfaces as one; a closed stdout (``| head``) is left to click, which exits quietly.
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with warnings.catch_warnings():
            warnings.showwarning = _echo_warning
            try:
                return fn(*args, **kwargs)
            except (click.ClickException, BrokenPipeError):
                raise
            except (TerrainNavError, OSError) as err:
                raise CLIError(one_line(err)) from err

    return wrapper


def usage_error(ctx, err) -> CLIError:
    """A click usage error (bad option value, missing argument, unknown command) as one line."""
    path = (getattr(err, "ctx", None) or ctx).command_path
    return CLIError(one_line(f"{path}: {one_line(err.format_message())} (see {path} --help)"))


class OneLineCommand(click.Command):
    """A command whose usage errors (bad option value, missing argument) are one
    line on stderr with exit code 2, like every other bad-input error."""

    def parse_args(self, ctx, args):
        try:
            return super().parse_args(ctx, args)
        except click.exceptions.NoArgsIsHelpError:
            raise
        except click.UsageError as err:
            raise usage_error(ctx, err) from err


# -- value types -------------------------------------------------------------------
class FiniteFloat(click.FloatRange):
    """``click.FloatRange`` that also refuses NaN and infinities."""

    def convert(self, value, param, ctx):
        rv = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return super().convert(rv, param, ctx)


class Numbers(click.ParamType):
    """``count`` comma-separated finite numbers (``"5,3"`` -> ``(5.0, 3.0)``), each in ``FiniteFloat(**limits)``.

    ``ints`` are the positions read as integers; ``increasing`` requires each
    value to exceed the one before (``LO,HI``); ``none`` is a word that means None.
    """

    def __init__(self, count, metavar, *, ints=(), increasing=False, none=(), **limits):
        self.count, self.name, self.ints, self.increasing, self.none = count, metavar, set(ints), increasing, none
        self.limits = FiniteFloat(**limits) if limits else FiniteFloat()

    def convert(self, value, param, ctx):
        if value is None or isinstance(value, tuple):
            return value
        text = str(value).strip()
        if text.lower() in self.none:
            return None
        parts = [t.strip() for t in text.split(",")]
        if len(parts) != self.count:
            self.fail(f"{value!r} is not {self.name} ({self.count} comma-separated numbers)", param, ctx)
        out = []
        for i, t in enumerate(parts):
            v = self.limits.convert(t, param, ctx)
            if i in self.ints:
                if v != int(v):
                    self.fail(f"{value!r}: {t!r} is not an integer", param, ctx)
                v = int(v)
            out.append(v)
        if self.increasing and any(b <= a for a, b in zip(out, out[1:])):
            self.fail(f"{value!r}: {self.name} must increase", param, ctx)
        return tuple(out)


class LambdaOrAuto(click.ParamType):
    """A λ value (a finite number >= 0) or ``auto``."""

    name = "L|auto"

    def convert(self, value, param, ctx):
        if isinstance(value, str) and value.strip().lower() == "auto":
            return "auto"
        try:
            lam = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is neither a number nor 'auto'", param, ctx)
        if not (math.isfinite(lam) and lam >= 0):
            self.fail(f"{value!r}: lambda must be finite and >= 0 (or 'auto')", param, ctx)
        return lam


class Lambdas(click.ParamType):
    """Comma-separated λ values, each a finite number >= 0 (``"0, 0.5,3"`` -> ``[0.0, 0.5, 3.0]``)."""

    name = "L,L,..."

    def convert(self, value, param, ctx):
        if isinstance(value, list):
            return value
        out = []
        for item in str(value).split(","):
            item = item.strip()
            if not item:
                continue
            try:
                lam = float(item)
            except ValueError:
                lam = math.nan
            if not (math.isfinite(lam) and lam >= 0):
                self.fail(f"{item!r} is not a finite number >= 0", param, ctx)
            out.append(lam)
        if not out:
            self.fail("give at least one value, e.g. 0,1,3", param, ctx)
        return out


#: Seeds: numpy's SeedSequence takes any integer >= 0; 32 bits are plenty.
SEED = click.IntRange(0, 2**32 - 1)
#: Probabilities.
PROBABILITY = FiniteFloat(0, 1)
#: Counts of things a run makes (trials, realisations): large, but not unbounded.
TRIALS = click.IntRange(1, 10**7)

class Length(click.ParamType):
    """A length in cells/hops (``3``) or metres (``300m``); an int when a whole number of hops."""

    name = "LENGTH"

    def convert(self, value, param, ctx):
        from ..errors import InvalidParameterError
        from ..units import parse_length

        try:
            v, unit = parse_length(value, param.opts[0] if param else "length")
        except InvalidParameterError as err:
            self.fail(str(err), param, ctx)
        if unit == "m":
            if v > 1e7:
                self.fail(f"{value!r} is over 10,000 km", param, ctx)
            return f"{v:g}m"
        if v != int(v) or v > 10_000:
            self.fail(f"{value!r} must be a whole number of hops up to 10000, or metres such as 300m", param, ctx)
        return int(v)


class ByteSize(click.ParamType):
    """A size in bytes: ``4G``, ``512M``, ``2GiB``, ``1500000000`` (binary units)."""

    name = "SIZE"
    _UNITS = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}

    def convert(self, value, param, ctx):
        if isinstance(value, int):
            return value
        import re

        mt = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(?:i?B)?\s*", str(value), flags=re.I)
        if not mt:
            self.fail(f"{value!r} is not a size such as 4G, 512M or 1500000000", param, ctx)
        n = float(mt.group(1)) * self._UNITS[mt.group(2).upper()]
        if not (1 <= n <= 2**50):
            self.fail(f"{value!r} is out of range (1 byte .. 1 PiB)", param, ctx)
        return int(n)


def _set_memory_limit(ctx, param, value):
    from .._validation import set_memory_limit

    set_memory_limit(value)
    return value


#: ``--memory-limit``: the one refusal threshold of every size estimate (default: a fraction of free RAM).
memory_limit_opt = click.option(
    "--memory-limit", type=ByteSize(), default=None, expose_value=False, callback=_set_memory_limit,
    is_eager=True, help="Refuse work estimated to need more memory than this (e.g. 8G) "
                        "[default: half of the memory available].")

seed_opt = click.option("--seed", type=SEED, default=0, show_default=True,
                        help="Seed of every random draw; the same seed gives the same output bit for bit.")
json_opt = click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
jobs_opt = click.option("--jobs", type=click.IntRange(1, 1024), default=1, show_default=True,
                        help="Local worker processes (results do not depend on it).")


def output_opt(required=True, help="Output file."):
    return click.option("-o", "--out", "output", type=click.Path(dir_okay=False), required=required, help=help)


# -- start / goal points ------------------------------------------------------
POINT_HELP = ("'row,col' (default), 'x,y' with --xy, 'lon,lat' with --lonlat, a corner name "
              "(top-left, top-right, bottom-left, bottom-right, centre) or 'node:N'")


def point_mode_options(fn):
    """Add ``--lonlat`` and ``--xy`` (alias ``--crs-coords``) flags, passed as ``point_mode``."""
    fn = click.option("--xy", "--crs-coords", "point_mode", flag_value="xy",
                      help="Points are map coordinates x,y in the map's CRS.")(fn)
    fn = click.option("--lonlat", "point_mode", flag_value="lonlat",
                      help="Points are lon,lat in degrees (WGS 84).")(fn)
    return click.option("--rowcol", "point_mode", flag_value="rowcol", default=True, hidden=True)(fn)


def start_opt(required=True):
    return click.option("--start", required=required, metavar="POINT", help=f"Start point: {POINT_HELP}.")


def goal_opt(required=True):
    return click.option("--goal", required=required, metavar="POINT", help=f"Goal point: {POINT_HELP}.")


def via_opt(fn):
    """``--via POINT``, repeatable: waypoints visited in order between start and goal."""
    return click.option("--via", "via", multiple=True, metavar="POINT",
                        help=f"A waypoint, visited between start and goal; repeat for several, in visiting "
                             f"order. Same forms as --start: {POINT_HELP}.")(fn)


def order_opt(fn):
    """``--order given|best|best-2opt``: the order the waypoints are visited in."""
    from ..planning.order import MAX_EXACT_WAYPOINTS
    from ..sources import ORDERS

    return click.option("--order", type=click.Choice(ORDERS), default="given", show_default=True,
                        help=f"Visit the waypoints as given, or in the order of least expected tour cost on the "
                             f"blockage prior: best (exact, up to {MAX_EXACT_WAYPOINTS} waypoints) or best-2opt "
                             f"(exact up to {MAX_EXACT_WAYPOINTS}, the 2-opt heuristic above).")(fn)


# -- "does this map reward looking?" for info / preview ------------------------------
_LOOK = ("looking", "looking_start", "looking_goal", "looking_point_mode", "looking_p", "looking_trials",
         "looking_budget", "looking_tune", "looking_seed")


def looking_options(fn):
    """Add ``--looking`` and its options to a command taking MAP.npz; the command
    receives one keyword ``looking`` (a dict of them, or None without ``--looking``)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        opts = {k: kwargs.pop(k) for k in _LOOK}
        look = None
        if opts.pop("looking"):
            look = {k[len("looking_"):]: v for k, v in opts.items()}
        return fn(*args, looking=look, **kwargs)

    opts = [
        click.option("--looking", is_flag=True,
                     help="Also say whether this map rewards looking: the map-only predicted gain and the "
                          "tuner's measured gain of the best lambda over SP (terrainnav.tuning), for a trip "
                          "--start -> --goal past three automatic oval obstacles."),
        click.option("--start", "looking_start", default="top-right", show_default=True, metavar="POINT",
                     help="With --looking: start point (row,col, corner name, node:N; see plan)."),
        click.option("--goal", "looking_goal", default="bottom-left", show_default=True, metavar="POINT",
                     help="With --looking: goal point."),
        click.option("--lonlat", "looking_point_mode", flag_value="lonlat", help="With --looking: points are lon,lat."),
        click.option("--xy", "looking_point_mode", flag_value="xy", help="With --looking: points are map x,y."),
        click.option("--rowcol", "looking_point_mode", flag_value="rowcol", default=True, hidden=True),
        click.option("--p-estimate", "looking_p", type=PROBABILITY, default=0.5, show_default=True,
                     help="With --looking: blockage probability of each obstacle."),
        click.option("--looking-trials", "looking_trials", type=click.IntRange(2, 10**6), default=16,
                     show_default=True, help="With --looking: realisations per finalist lambda."),
        click.option("--looking-budget", "looking_budget", type=FiniteFloat(min=0, min_open=True),
                     default=30.0, show_default=True, help="With --looking: seconds for the tuner."),
        click.option("--tune/--no-tune", "looking_tune", default=True, show_default=True,
                     help="With --looking: run the tuner (--no-tune: the map-only prediction alone)."),
        click.option("--looking-seed", "looking_seed", type=SEED, default=0, show_default=True,
                     help="With --looking: seed of the obstacles' placement and the tuner."),
    ]
    for o in reversed(opts):
        wrapper = o(wrapper)
    return wrapper


# -- reading a DEM (info / preview of a DEM rather than a map) -------------------------
def dem_read_options(fn):
    """Add ``--bbox``, ``--bbox-crs`` and ``--size``: the part of a DEM given instead of a map file."""
    opts = [
        click.option("--bbox", type=Numbers(4, "W,S,E,N"), default=None, metavar="W,S,E,N",
                     help="A DEM only: the box to read, lon/lat degrees (or in --bbox-crs)."),
        click.option("--bbox-crs", default="EPSG:4326", show_default=True, metavar="EPSG:N|map",
                     help="A DEM only: CRS of --bbox (a CRS string, or map for the DEM's own units)."),
        click.option("--size", type=click.IntRange(2, 100_000), default=None, metavar="N",
                     help="A DEM only: N x N cells (read from the coarsest overview that has them)."),
    ]
    for o in reversed(opts):
        fn = o(fn)
    return fn


def check_dem_only(path, *, bbox=None, size=None, looking=None):
    """Refuse options that apply to the other kind of input: --bbox/--size to a map, --looking to a DEM."""
    from ..errors import InvalidParameterError

    if bbox is not None or size is not None:
        opt = "--bbox" if bbox is not None else "--size"
        raise InvalidParameterError(f"{opt} reads part of a DEM; {path} is a map file (build-graph --bbox/--size "
                                    f"makes a map of a part)")
    if looking is not None:
        raise InvalidParameterError(f"--looking needs a map file; {path} is a DEM (build one with "
                                    f"`terrainnav build-graph {path} -o MAP.npz`)")
