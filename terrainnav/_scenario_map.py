"""Reading version 2 scenario JSON: a map file's reference plus start, goal, waypoints and obstacles.

The document is checked field by field before the map is touched.  Then the
map file is found (a relative path is read from the scenario file's folder),
its sha256 compared with the recorded one, and only then loaded with
:func:`terrainnav.map.load_map`, which validates every array.  Node and edge
ids are checked against the map's graph last.  Every failure is one
:class:`~terrainnav.errors.InvalidScenarioError` line naming the scenario (and,
for the map, its path).
"""

from __future__ import annotations

import logging
import os
import stat
from pathlib import Path

from . import _fields as F
from ._validation import short_repr
from .errors import BudgetExceeded, InvalidMapError, InvalidScenarioError
from .scenario import _SHA256, MapRef, Scenario, file_sha256

log = logging.getLogger("terrainnav")

#: Longest map path a scenario may record (characters).
MAX_PATH = 4096
#: Version 1 fields that a version 2 scenario takes from its map instead.
MAP_FIELDS = ("n_nodes", "edges", "visibility", "visibility_meta", "coords", "grid_shape", "heights", "elevation",
              "cell_size", "crs", "transform", "height_range")


def check_map_field(d, fail) -> tuple:
    """``(path, sha256)`` of the ``map`` object: a non-empty path string and 64 hex digits."""
    m = d.get("map")
    if not isinstance(m, dict):
        fail(f"'map' must be an object with 'path' and 'sha256', got {short_repr(m, 30)}")
    path, sha = m.get("path"), m.get("sha256")
    if not isinstance(path, str) or not path.strip() or len(path) > MAX_PATH or "\0" in path:
        fail(f"'map.path' must be the map file's path (a non-empty string), got {short_repr(path, 40)}")
    if not isinstance(sha, str) or not _SHA256.fullmatch(sha.lower()):
        fail(f"'map.sha256' must be 64 hex digits, got {short_repr(sha, 40)}")
    return path, sha.lower()


def map_file(path: str, folder) -> Path:
    """Where the recorded ``path`` points: as is when absolute, else from ``folder``."""
    p = Path(path)
    return p if p.is_absolute() else Path(folder) / p


def open_map(p: Path, sha: str, src: str, fail):
    """The :class:`~terrainnav.map.Map` in ``p``, once its bytes hash to ``sha``."""
    from .map import load_map

    try:
        mode = os.stat(p).st_mode
    except (OSError, ValueError):
        fail(f"map {p} not found (the scenario is made on it; put it back or remake the scenario)")
    if not stat.S_ISREG(mode):
        fail(f"map {p} is not a regular file")
    try:
        got = file_sha256(p)
    except OSError as err:
        fail(f"cannot read map {p}: {err.strerror or err}")
    if got != sha:
        fail(f"map {p} has changed since the scenario was made (sha256 {got[:12]}..., the scenario "
             f"expects {sha[:12]}...); remake the scenario on this map")
    try:
        return load_map(p)
    except InvalidMapError as err:
        fail(f"its map does not load: {err}")
    except BudgetExceeded as err:
        raise BudgetExceeded(f"{src}: {err}") from None


def scenario_visibility(m, need=False):
    """The visibility a scenario on the map ``m`` plans with: the map's own (its
    stored matrix, or its model answering on demand), or, when the map has
    none, each node's incident edges (said on the ``terrainnav`` logger;
    refused with ``need``)."""
    from .visibility import Visibility

    v = m.visibility
    if v is None:
        if need:
            raise InvalidScenarioError("the map has no visibility; rebuild it with build-graph --visibility gate|los")
        log.warning("the map has no visibility; using incident edges only")
        return Visibility.incident_only(m.graph)
    return v  # on-demand visibility stays on demand (it pickles as its model for worker processes)


def from_map_dict(d, src: str, folder, fail) -> Scenario:
    """The scenario of a version 2 document ``d`` (its header already checked)."""
    from ._scenario_json import (check_endpoints, check_name, check_object, check_obstacles,
                                 check_scenario_stops, check_waypoints)
    from .scenario import MAX_WAYPOINTS

    for key in ("map", "start", "goal", "obstacles"):
        if key not in d:
            fail(f"missing field {key!r}")
    path, sha = check_map_field(d, fail)
    inlined = [k for k in MAP_FIELDS if k in d]
    if inlined:
        fail(f"{inlined[0]!r} is a version 1 field; a version 2 scenario takes its graph, visibility and "
             f"terrain from its map")
    for label in ("start", "goal"):
        if not F.is_int(d[label]):
            fail(f"'{label}' = {short_repr(d[label])} is not a node id")
    if not isinstance(d["obstacles"], list):
        fail("'obstacles' must be a list")
    w = d.get("waypoints")
    if w is not None and (not isinstance(w, list) or not all(F.is_int(v) for v in w)):
        fail("'waypoints' must be a list of node ids")
    if w is not None and len(w) > MAX_WAYPOINTS:
        fail(f"'waypoints' holds {len(w)} nodes; a scenario takes at most {MAX_WAYPOINTS}")
    name = check_name(d, fail)
    meta = check_object(d, "meta", fail)
    p = map_file(path, folder)
    m = open_map(p, sha, src, fail)
    g = m.graph
    start, goal = check_endpoints(d, g.n_nodes, fail)
    waypoints = check_waypoints(d, g.n_nodes, fail)
    check_scenario_stops(start, waypoints, goal, g, m.terrain, fail)
    obstacles = check_obstacles(d["obstacles"], g.n_edges, fail)
    return Scenario(g, scenario_visibility(m), start, goal, obstacles, m.terrain, name, meta, waypoints,
                    MapRef(str(p), sha))
