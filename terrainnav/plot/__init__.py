"""Figures: mission previews, map summaries, and the experiments' and tuner's plots.

Every map figure function takes ``ax=None`` (a new figure is made when it is
None) and returns the Axes it drew on.  Figures are drawn from results
(missions, plans, maps, trial rows); none runs a simulation.  matplotlib is
imported inside the functions, so ``import terrainnav.plot`` stays light, and
only this package imports it.

- :mod:`.frame`: grid cells to plot coordinates, palette, new axes, saving;
- :mod:`.decorations`: scale bar, north arrow, point labels, legends;
- :mod:`.terrain`: hillshaded elevation with contours;
- :mod:`.mission`: mission previews;
- :mod:`.tour`: a tour's waypoints and leg numbers on a preview;
- :mod:`.summaries`: visibility counts, vantage points, cost surface (no route);
- :mod:`.experiments`: the paper experiments' figures;
- :mod:`.tuning`: the λ tuner's figure.

See ``docs/previews.md`` for how to read a preview.
"""

from .decorations import label_boxes
from .experiments import (baselines_figure, draw_plateau_map, plateau_map_figure, procedural_improvement_figure,
                          procedural_maps_figure, rpp_scaling_figure, terrain_routes_figure, waypoints_figure)
from .frame import OKABE_ITO, VANTAGE_COLOURS, close, save_preview, use_file_backend
from .mission import mission_caption, plot_mission
from .summaries import plot_cost_surface, plot_vantage_points, plot_visibility_counts, plot_visibility_summary
from .terrain import plot_terrain
from .trees import plot_tree
from .tuning import plot_tuning

__all__ = [
    "OKABE_ITO", "VANTAGE_COLOURS", "baselines_figure", "close", "draw_plateau_map", "label_boxes", "mission_caption",
    "plateau_map_figure", "plot_cost_surface", "plot_mission", "plot_terrain", "plot_tree", "plot_tuning",
    "plot_vantage_points",
    "plot_visibility_counts", "plot_visibility_summary", "procedural_improvement_figure", "procedural_maps_figure",
    "rpp_scaling_figure", "save_preview", "terrain_routes_figure", "use_file_backend", "waypoints_figure",
]
