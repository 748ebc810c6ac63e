"""The paper's experiments, one module per table (see ``docs/reproduction.md``).

Each module exposes ``run(out_dir, *, quick=False, seed=0, jobs=1,
progress=True, dask=None, preset="paper", **options) -> dict`` and writes
``table.md``, ``table.csv``, ``trials.csv``, its figures and ``run.json``;
:mod:`terrainnav.experiments.common` holds the shared machinery.
"""

from __future__ import annotations

import importlib

#: Experiment name (CLI) -> module under terrainnav.experiments.
EXPERIMENTS = {
    "plateau": "plateau",
    "procedural": "procedural",
    "terrain": "terrain",
    "ablation": "ablation",
    "rpp-scaling": "rpp_scaling",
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
    """Run experiment ``name`` into ``out_dir`` (see the module docstrings)."""
    return get(name).run(out_dir, **kwargs)
