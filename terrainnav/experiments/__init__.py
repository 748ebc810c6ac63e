"""The paper's experiments, one module per table (see ``docs/reproduction.md``).

Every experiment module exposes one entry point::

    run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None,
        preset="paper", **options) -> dict

and writes into ``out_dir``: ``table.md``, ``table.csv``, ``trials.csv``,
its figures (PNG, drawn by :mod:`terrainnav.plot` from the results) and
``run.json``.  ``terrainnav experiment NAME`` calls it.  A new experiment is
written like this::

    from ..pool import run_units
    from ..seeds import derived_seed
    from .output import Clock, fmt, prepare_out_dir, write_run_json, write_table, write_trials
    from .units import simulate_unit

    def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, **options):
        clock = Clock()
        out = prepare_out_dir(out_dir)
        units = [...]                                   # picklable work descriptions
        parts = run_units(simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc="mine")
        records = [rec for part in parts for rec in part]   # terrainnav.records.Trial
        write_trials(out, records)
        rows = [...]                                    # list of dicts, one per table row
        write_table(out, rows, [("n", "N", str), ("mean", "Mean", fmt)], title="Mine")
        return write_run_json(out, "mine", seed=seed, quick=quick, options=options, clock=clock)

- A worker (``simulate_unit`` or your own) must be a module-level function
  (it is pickled to worker processes or Dask workers); its result may depend
  only on its unit, so that ``--jobs`` and ``--dask`` never change the
  numbers.  Seed a unit with :func:`terrainnav.seeds.derived_seed` of the run
  seed and the unit's key, never with its position in a queue
  (:mod:`terrainnav.experiments.units`).
- :func:`terrainnav.records.summarize` gives mean/std rows over the connected
  runs, :func:`~terrainnav.experiments.output.run_counts` their "Num. Runs";
  :func:`~terrainnav.experiments.output.fmt_mean_std` prints ``43.75 / 16.05``
  as the paper does.
"""

from __future__ import annotations

import importlib
import shutil
import socket
from pathlib import Path

#: Experiment name (CLI) -> module under terrainnav.experiments.
EXPERIMENTS = {
    "plateau": "plateau",
    "procedural": "procedural",
    "terrain": "terrain",
    "ablation": "ablation",
    "rpp-scaling": "rpp_scaling",
    "waypoints": "waypoints",
    "baselines": "baselines",
}


def get(name: str):
    """The module of experiment ``name`` (imported on demand)."""
    mod = EXPERIMENTS.get(name)
    if mod is None:
        raise ValueError(f"unknown experiment {name!r}; choose one of {', '.join(EXPERIMENTS)}")
    try:
        return importlib.import_module(f"terrainnav.experiments.{mod}")
    except ModuleNotFoundError as err:
        if err.name == f"terrainnav.experiments.{mod}":
            raise ValueError(f"experiment {name!r} is not available in this installation "
                             f"(module terrainnav.experiments.{mod} is missing)") from err
        raise


def run(name: str, out_dir, **kwargs) -> dict:
    """Run experiment ``name`` into ``out_dir`` (see the module docstrings).

    A Dask scheduler given as an address is reached first, before any work;
    a run that fails removes ``out_dir`` again when it created it.
    """
    mod = get(name)
    check_dask_address(kwargs.get("dask"))
    out = Path(out_dir)
    created = not out.exists()
    try:
        return mod.run(out_dir, **kwargs)
    except BaseException:
        if created and out.is_dir():
            shutil.rmtree(out, ignore_errors=True)
        raise


def check_dask_address(address, timeout: float = 5.0) -> None:
    """Refuse a ``tcp://host:port`` scheduler address that is malformed or where
    nothing answers, in ``timeout`` seconds rather than Dask's 30."""
    if address is None or not isinstance(address, str):
        return
    from urllib.parse import urlsplit

    from ..errors import InvalidParameterError

    u = urlsplit(address if "://" in address else "tcp://" + address)
    if u.scheme != "tcp":
        return  # tls://, ucx://, ...: left to dask.distributed
    try:
        host, port = u.hostname, u.port
    except ValueError:
        host = port = None
    if not host or port is None:
        raise InvalidParameterError(f"dask scheduler address {address!r} is not tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as err:
        raise InvalidParameterError(f"no Dask scheduler answers at {address!r} "
                                    f"({err.strerror or type(err).__name__})") from None
