"""`Scenario`: a map plus start, goal and uncertain obstacles.

An *obstacle* is a group of undirected edges blocked together, with a
probability ``p``.  The probabilities are ground truth for simulation: the
planners never read them (RPP, which is given the prior, is the exception).
A *realisation* is the tuple of obstacle indices blocked in one trial.

Scenario JSON (``"format": "terrainnav-scenario"``, ``docs/formats.md``) comes
in two versions.  A scenario made on a map file (it has a :class:`MapRef`) is
written as version 2: a reference to the map (path and sha256 of its bytes)
plus start, goal, waypoints and obstacles, so its size does not grow with the
map.  Any other scenario (the paper's environments, a map held only in
memory) is written as version 1, with its graph and visibility lists inlined.
Both are read.
"""

from __future__ import annotations

import hashlib
import json
import numbers
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ._io import atomic_open
from ._validation import short_repr
from .errors import InvalidScenarioError
from .graph import Graph
from .visibility import Visibility

FORMAT = "terrainnav-scenario"
#: The version written for a scenario with a map file (:class:`MapRef`); 1 otherwise.
VERSION = 2
#: Scenario versions this terrainnav reads.
READ_VERSIONS = (1, 2)
#: Most waypoints a scenario takes.
MAX_WAYPOINTS = 1000
_SHA256 = re.compile(r"[0-9a-f]{64}")


def file_sha256(path) -> str:
    """Hex sha256 of the bytes of the file ``path`` (read in 1 MiB blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True)
class MapRef:
    """The map file a scenario is made on: its absolute ``path`` and the
    ``sha256`` (hex) of its bytes when the scenario was made.

    ``MapRef.of(path)`` hashes the file now.
    """

    path: str
    sha256: str

    def __post_init__(self):
        if not isinstance(self.path, (str, os.PathLike)) or not str(self.path):
            raise InvalidScenarioError(f"map path must be a file path, got {self.path!r}")
        object.__setattr__(self, "path", os.path.abspath(os.fspath(self.path)))
        sha = self.sha256.lower() if isinstance(self.sha256, str) else None
        if sha is None or not _SHA256.fullmatch(sha):
            raise InvalidScenarioError(f"map sha256 must be 64 hex digits, got {self.sha256!r}")
        object.__setattr__(self, "sha256", sha)

    @classmethod
    def of(cls, path) -> "MapRef":
        """The reference of the map file ``path`` as it is now."""
        return cls(os.fspath(path), file_sha256(path))

    def relative_to(self, folder) -> str:
        """The path as a scenario file in ``folder`` records it: relative (``/``
        separated) when the map lies in ``folder`` or below, else absolute."""
        base = Path(os.path.abspath(folder))
        p = Path(self.path)
        if p.is_relative_to(base):
            return p.relative_to(base).as_posix()
        return str(p)


def check_scenario_path(path):
    """Refuse an output path for a scenario that does not end in ``.json`` or cannot be written."""
    from ._io import check_output_path
    from .errors import InvalidParameterError

    p = check_output_path(path)
    if p.suffix.lower() != ".json":
        raise InvalidParameterError(f"{p}: a scenario file is JSON; name it {p.stem or p.name}.json")
    return p


@dataclass(frozen=True, eq=False)
class Obstacle:
    """Undirected edges blocked together, with probability ``p``.

    ``meta`` may describe its shape for plots (e.g. ``{"kind": "oval",
    "center_rc": [r, c], "radii": [a, b]}``) and why it was placed.
    """

    edges: np.ndarray
    p: float = 0.5
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        e = np.unique(np.asarray(self.edges, dtype=np.int64).ravel())
        e.flags.writeable = False
        object.__setattr__(self, "edges", e)
        try:
            p = float(self.p)
        except (TypeError, ValueError, OverflowError):
            p = float("nan")
        if not (0.0 <= p <= 1.0):
            raise InvalidScenarioError(f"obstacle probability must be in [0, 1], got {self.p!r}")
        object.__setattr__(self, "p", p)


def _is_node_id(v) -> bool:
    return isinstance(v, (numbers.Integral, np.integer)) and not isinstance(v, (bool, np.bool_))


def check_waypoint_ids(waypoints, n_nodes: int) -> tuple:
    """``waypoints`` as a tuple of ints, each a node id in ``0..n_nodes-1``, at most
    :data:`MAX_WAYPOINTS` of them (``None``: none); InvalidScenarioError otherwise."""
    if waypoints is None:
        return ()
    if isinstance(waypoints, (str, bytes, dict)) or not hasattr(waypoints, "__iter__"):
        raise InvalidScenarioError(f"waypoints must be a sequence of node ids, got {type(waypoints).__name__}")
    if hasattr(waypoints, "__len__") and len(waypoints) > MAX_WAYPOINTS:
        raise InvalidScenarioError(f"{len(waypoints)} waypoints; a scenario takes at most {MAX_WAYPOINTS}")
    out = []
    for i, v in enumerate(waypoints):
        if i >= MAX_WAYPOINTS:
            raise InvalidScenarioError(f"more than {MAX_WAYPOINTS} waypoints; a scenario takes at most {MAX_WAYPOINTS}")
        if not _is_node_id(v) or not 0 <= int(v) < n_nodes:
            raise InvalidScenarioError(f"waypoints[{i}] = {short_repr(v)} is not a node id in 0..{n_nodes - 1}")
        out.append(int(v))
    return tuple(out)


def check_stops(stops, graph, terrain=None) -> None:
    """Refuse stops ``(start, *waypoints, goal)`` in which a waypoint equals its neighbour
    (a leg of no length), or, with a grid ``terrain``, a stop on an invalid (nodata) cell."""
    names = ["start", *(f"waypoints[{i}]" for i in range(len(stops) - 2)), "goal"]
    for i in range(1, len(stops)):
        if stops[i] == stops[i - 1] and len(stops) > 2:
            raise InvalidScenarioError(f"{names[i]} = {stops[i]} equals its neighbour {names[i - 1]} in the order "
                                       f"start, waypoints, goal (a leg of no length)")
    rc = graph.node_rc
    valid = getattr(terrain, "valid", None)
    if rc is not None and valid is not None and tuple(np.shape(valid)) == tuple(graph.grid_shape or ()):
        for name, v in zip(names, stops):
            r, c = (int(x) for x in rc[v])
            if not valid[r, c]:
                raise InvalidScenarioError(f"{name} = node {v} lies on an invalid (nodata) cell "
                                           f"(row {r}, col {c})")


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem: graph, visibility, start, goal, obstacles.

    ``terrain`` (optional) carries heights and georeferencing for grid maps.
    ``waypoints`` are node ids visited in this order between start and goal
    (none by default); no stop of :attr:`stops` may equal its neighbour.  ``map_ref`` (a
    :class:`MapRef`) names the map file the graph, visibility and terrain
    come from; :meth:`save` then writes a version 2 file that references it.
    """

    graph: Graph
    visibility: Visibility
    start: int
    goal: int
    obstacles: tuple = ()
    terrain: object = None
    name: str = ""
    meta: dict = field(default_factory=dict)
    waypoints: tuple = ()
    map_ref: MapRef | None = None

    def __post_init__(self):
        g = self.graph
        for label in ("start", "goal"):
            v = getattr(self, label)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Integral, np.integer)):
                raise InvalidScenarioError(f"{label} must be a node id, got {v!r}")
            if not 0 <= int(v) < g.n_nodes:
                raise InvalidScenarioError(f"{label} {int(v)} is not a node (nodes are 0..{g.n_nodes - 1})")
            object.__setattr__(self, label, int(v))
        object.__setattr__(self, "waypoints", check_waypoint_ids(self.waypoints, g.n_nodes))
        if self.map_ref is not None and not isinstance(self.map_ref, MapRef):
            raise InvalidScenarioError(f"map_ref must be a MapRef or None, got {type(self.map_ref).__name__}")
        if self.start == self.goal:
            raise InvalidScenarioError(f"start and goal are the same node ({self.start})")
        check_stops(self.stops, g, self.terrain)
        if (self.visibility.n_nodes, self.visibility.n_edges) != (g.n_nodes, g.n_edges):
            raise InvalidScenarioError("visibility does not match the graph's nodes and edges")
        obs = tuple(self.obstacles)
        for i, o in enumerate(obs):
            if not isinstance(o, Obstacle):
                raise InvalidScenarioError(f"obstacles[{i}] is not an Obstacle")
            if len(o.edges) and (o.edges[0] < 0 or o.edges[-1] >= g.n_edges):
                raise InvalidScenarioError(f"obstacles[{i}] names an edge outside 0..{g.n_edges - 1}")
        object.__setattr__(self, "obstacles", obs)

    # -- stops ---------------------------------------------------------------
    @property
    def stops(self) -> tuple:
        """``(start, *waypoints, goal)``: the nodes a mission visits, in order."""
        return (self.start, *self.waypoints, self.goal)

    @property
    def n_legs(self) -> int:
        """Legs of a mission: ``len(waypoints) + 1``."""
        return len(self.waypoints) + 1

    def with_waypoints(self, waypoints) -> "Scenario":
        """A copy with ``waypoints`` (node ids, visited in that order) instead of its own."""
        return replace(self, waypoints=tuple(waypoints), meta=dict(self.meta))

    # -- realisations -------------------------------------------------------
    @property
    def n_obstacles(self) -> int:
        return len(self.obstacles)

    @property
    def probabilities(self) -> np.ndarray:
        return np.array([o.p for o in self.obstacles], dtype=np.float64)

    def blocked_mask(self, blocked) -> np.ndarray:
        """Boolean mask over undirected edges of the obstacles in ``blocked``."""
        mask = np.zeros(self.graph.n_edges, dtype=bool)
        for i in blocked:
            i = int(i)
            if not 0 <= i < len(self.obstacles):
                raise InvalidScenarioError(f"realisation names obstacle {i}; the scenario has {len(self.obstacles)}")
            mask[self.obstacles[i].edges] = True
        return mask

    def obstacle_mask(self) -> np.ndarray:
        """Edges that belong to some obstacle, whatever its probability."""
        return self.blocked_mask(range(len(self.obstacles)))

    def uncertain_mask(self) -> np.ndarray:
        """Edges that belong to some obstacle with 0 < p."""
        return self.blocked_mask([i for i, o in enumerate(self.obstacles) if o.p > 0])

    def draw_realization(self, rng: np.random.Generator) -> tuple:
        """Obstacle indices blocked in one draw (each independently with its ``p``)."""
        u = rng.random(len(self.obstacles))
        return tuple(int(i) for i in np.flatnonzero(u < self.probabilities))

    def with_probability(self, p: float) -> "Scenario":
        """The same scenario with every obstacle's probability set to ``p``."""
        obs = tuple(Obstacle(o.edges, p, dict(o.meta)) for o in self.obstacles)
        return replace(self, obstacles=obs, meta=dict(self.meta))

    # -- JSON ---------------------------------------------------------------
    def to_dict(self, folder=None) -> dict:
        """The scenario's JSON document: version 2 when it has a ``map_ref``
        (the map's path recorded relative to ``folder``, the scenario file's
        folder, when the map lies in it or below; absolute otherwise or
        without ``folder``), else version 1."""
        if self.map_ref is not None:
            return self._v2_dict(folder)
        return self._v1_dict()

    def _obstacles_json(self) -> list:
        return [{"edges": o.edges.tolist(), "p": o.p, **({"meta": o.meta} if o.meta else {})}
                for o in self.obstacles]

    def _v2_dict(self, folder) -> dict:
        ref = self.map_ref
        d = {
            "format": FORMAT,
            "version": 2,
            "name": self.name,
            "map": {"path": ref.path if folder is None else ref.relative_to(folder), "sha256": ref.sha256},
            "start": self.start,
            "goal": self.goal,
            "waypoints": list(self.waypoints),
            "obstacles": self._obstacles_json(),
        }
        if self.meta:
            d["meta"] = self.meta
        return d

    def _v1_dict(self) -> dict:
        g = self.graph
        slots = g.slots(g.edges[:, 0], g.edges[:, 1])
        back = g.slots(g.edges[:, 1], g.edges[:, 0])
        m = self.visibility.matrix()
        d = {
            "format": FORMAT,
            "version": 1,
            "name": self.name,
            "n_nodes": g.n_nodes,
            "edges": [[int(u), int(v), float(a), float(b)]
                      for (u, v), a, b in zip(g.edges, g.cost[slots], g.cost[back])],
            "visibility": [m.indices[m.indptr[i]:m.indptr[i + 1]].tolist() for i in range(g.n_nodes)],
            "start": self.start,
            "goal": self.goal,
            "obstacles": self._obstacles_json(),
        }
        if self.waypoints:
            d["waypoints"] = list(self.waypoints)
        if g.node_rc is not None:
            d["coords"] = g.node_rc.tolist()
        if g.grid_shape is not None:
            d["grid_shape"] = list(g.grid_shape)
        t = self.terrain
        if t is not None and g.node_rc is not None:
            r, c = g.node_rc[:, 0], g.node_rc[:, 1]
            d["heights"] = t.heights[r, c].tolist()
            d["elevation"] = t.elevation[r, c].tolist()
            d["cell_size"] = list(t.cell_size)
            if t.crs is not None:
                d["crs"] = t.crs
            if t.transform is not None:
                d["transform"] = list(t.transform)
            if t.height_range is not None:
                d["height_range"] = list(t.height_range)
        if self.meta:
            d["meta"] = self.meta
        return d

    def save(self, path) -> None:
        """Write scenario JSON atomically (no partial file on failure); the name must end
        in ``.json``.  Version 2 (referencing the map file) with a ``map_ref``, else version 1."""
        check_scenario_path(path)
        text = json.dumps(self.to_dict(Path(path).parent), separators=(",", ":"))
        with atomic_open(path, "w") as fh:
            fh.write(text)

    @classmethod
    def from_dict(cls, d: dict, source: str = "scenario", folder=None) -> "Scenario":
        """The scenario a JSON document describes; InvalidScenarioError (one line naming
        ``source`` and the field) for anything that breaks the format.  A version 2
        document's relative map path is read from ``folder`` (default: the current one)."""
        from ._scenario_json import from_dict

        return from_dict(d, source, folder)

    @classmethod
    def load(cls, path) -> "Scenario":
        """Read scenario JSON.

        Raises InvalidScenarioError, one line naming the file, whatever is
        wrong: missing or special file, a map archive or other binary, text
        that is not UTF-8 or not JSON, JSON nested too deeply, or a field
        that breaks the format; for version 2, a referenced map file that is
        missing, has changed since the scenario was made (its sha256 differs)
        or does not load; BudgetExceeded when its grid would not fit the
        memory limit.
        """
        from ._scenario_json import load

        return load(path)
