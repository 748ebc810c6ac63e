"""The paper's environments, each a builder returning a :class:`~terrainnav.scenario.Scenario`.

- :func:`plateau` -- the fixed 12 x 12 plateau map (§V-A, Fig. 3);
- :func:`procedural` -- generated plateau maps by category (§V-B);
- :func:`natural_terrain` -- a DEM with three oval obstacles (§V-C, Fig. 4).

The builders import only numpy/scipy; the DEM reader (rasterio) and the
planner are imported when a builder needs them.  (The functions ``plateau``
and ``procedural`` share their names with their modules; the names here are
the functions.)
"""

from __future__ import annotations

from .plateau import build_plateau_scenario, plateau
from .procedural import CATEGORIES, procedural
from .terrain import natural_terrain

__all__ = ["CATEGORIES", "build_plateau_scenario", "natural_terrain", "plateau", "procedural"]
