"""The paper's environments, each a builder returning a :class:`~terrainnav.scenario.Scenario`.

- :func:`plateau_map` -- the fixed 12 x 12 plateau map (§V-A, Fig. 3);
- :func:`procedural_map` -- generated plateau maps by category (§V-B);
- :func:`natural_terrain` -- a DEM with three oval obstacles (§V-C, Fig. 4).

The builders import only numpy/scipy; the DEM reader (rasterio) and the
planner are imported when a builder needs them.  ``plateau_map`` and
``procedural_map`` are the functions ``plateau.plateau`` and
``procedural.procedural`` (the modules keep their own names).
"""

from __future__ import annotations

from .plateau import build_plateau_scenario
from .plateau import plateau as plateau_map
from .procedural import CATEGORIES
from .procedural import procedural as procedural_map
from .terrain import natural_terrain

__all__ = ["CATEGORIES", "build_plateau_scenario", "natural_terrain", "plateau_map", "procedural_map"]
