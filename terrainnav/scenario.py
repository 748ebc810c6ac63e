"""`Scenario`: a map plus start, goal and uncertain obstacles.

An *obstacle* is a group of undirected edges blocked together, with a
probability ``p``.  The probabilities are ground truth for simulation: the
planners never read them (RPP, which is given the prior, is the exception).
A *realisation* is the tuple of obstacle indices blocked in one trial.

Scenario JSON (``"format": "terrainnav-scenario", "version": 1``) is described
in ``docs/formats.md``.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_open, read_json
from .errors import InvalidScenarioError
from .graph import Graph
from .visibility import Visibility

FORMAT = "terrainnav-scenario"
VERSION = 1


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
        p = float(self.p)
        if not (0.0 <= p <= 1.0):
            raise InvalidScenarioError(f"obstacle probability must be in [0, 1], got {self.p!r}")
        object.__setattr__(self, "p", p)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem: graph, visibility, start, goal, obstacles.

    ``terrain`` (optional) carries heights and georeferencing for grid maps.
    """

    graph: Graph
    visibility: Visibility
    start: int
    goal: int
    obstacles: tuple = ()
    terrain: object = None
    name: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        g = self.graph
        for label in ("start", "goal"):
            v = getattr(self, label)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Integral, np.integer)):
                raise InvalidScenarioError(f"{label} must be a node id, got {v!r}")
            if not 0 <= int(v) < g.n_nodes:
                raise InvalidScenarioError(f"{label} {int(v)} is not a node (nodes are 0..{g.n_nodes - 1})")
            object.__setattr__(self, label, int(v))
        if self.start == self.goal:
            raise InvalidScenarioError(f"start and goal are the same node ({self.start})")
        if (self.visibility.n_nodes, self.visibility.n_edges) != (g.n_nodes, g.n_edges):
            raise InvalidScenarioError("visibility does not match the graph's nodes and edges")
        obs = tuple(self.obstacles)
        for i, o in enumerate(obs):
            if not isinstance(o, Obstacle):
                raise InvalidScenarioError(f"obstacles[{i}] is not an Obstacle")
            if len(o.edges) and (o.edges[0] < 0 or o.edges[-1] >= g.n_edges):
                raise InvalidScenarioError(f"obstacles[{i}] names an edge outside 0..{g.n_edges - 1}")
        object.__setattr__(self, "obstacles", obs)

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
        return Scenario(self.graph, self.visibility, self.start, self.goal, obs,
                        self.terrain, self.name, dict(self.meta))

    # -- JSON ---------------------------------------------------------------
    def to_dict(self) -> dict:
        g = self.graph
        slots = g.slots(g.edges[:, 0], g.edges[:, 1])
        back = g.slots(g.edges[:, 1], g.edges[:, 0])
        m = self.visibility.matrix()
        d = {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "n_nodes": g.n_nodes,
            "edges": [[int(u), int(v), float(a), float(b)]
                      for (u, v), a, b in zip(g.edges, g.cost[slots], g.cost[back])],
            "visibility": [m.indices[m.indptr[i]:m.indptr[i + 1]].tolist() for i in range(g.n_nodes)],
            "start": self.start,
            "goal": self.goal,
            "obstacles": [{"edges": o.edges.tolist(), "p": o.p, **({"meta": o.meta} if o.meta else {})}
                          for o in self.obstacles],
        }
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
        """Write scenario JSON atomically (no partial file on failure)."""
        text = json.dumps(self.to_dict(), separators=(",", ":"))
        with atomic_open(path, "w") as fh:
            fh.write(text)

    @classmethod
    def from_dict(cls, d: dict, source: str = "scenario") -> "Scenario":
        return _from_dict(d, source)

    @classmethod
    def load(cls, path) -> "Scenario":
        return _from_dict(read_json(path, "scenario", InvalidScenarioError), str(Path(path)))


def _from_dict(d, src: str) -> Scenario:
    def fail(msg):
        raise InvalidScenarioError(f"{src}: {msg}")

    if not isinstance(d, dict):
        fail("top level must be a JSON object")
    if d.get("format") != FORMAT:
        fail(f"'format' must be {FORMAT!r}, got {d.get('format')!r}")
    if d.get("version") != VERSION:
        fail(f"unsupported version {d.get('version')!r} (this terrainnav reads version {VERSION})")
    for key in ("n_nodes", "edges", "visibility", "start", "goal", "obstacles"):
        if key not in d:
            fail(f"missing field {key!r}")
    n = d["n_nodes"]
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        fail(f"'n_nodes' must be an integer >= 2, got {n!r}")
    edges = d["edges"]
    if not isinstance(edges, list) or not edges:
        fail("'edges' must be a non-empty list of [u, v, cost_uv, cost_vu]")
    uv, cuv, cvu = [], [], []
    seen = set()
    for i, e in enumerate(edges):
        if not (isinstance(e, list) and len(e) == 4):
            fail(f"edges[{i}] must be [u, v, cost_uv, cost_vu]")
        u, v, a, b = e
        for name, x in (("u", u), ("v", v)):
            if not isinstance(x, int) or isinstance(x, bool) or not 0 <= x < n:
                fail(f"edges[{i}]: {name} = {x!r} is not a node id in 0..{n - 1}")
        if u == v:
            fail(f"edges[{i}] is a self-loop at node {u}")
        for name, x in (("cost_uv", a), ("cost_vu", b)):
            if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x) or x <= 0:
                fail(f"edges[{i}]: {name} = {x!r} must be a finite number > 0")
        key = (min(u, v), max(u, v))
        if key in seen:
            fail(f"edges[{i}] repeats edge {key[0]}-{key[1]}")
        seen.add(key)
        uv.append((u, v)); cuv.append(a); cvu.append(b)
    uv = np.array(uv, dtype=np.int64)
    rc = shape = None
    if "coords" in d:
        rc = np.asarray(d["coords"], dtype=np.int64)
        if rc.shape != (n, 2):
            fail(f"'coords' must hold one [row, col] per node ({n}), got shape {rc.shape}")
        shape = tuple(d.get("grid_shape") or (int(rc[:, 0].max()) + 1, int(rc[:, 1].max()) + 1))
    graph = Graph.from_edges(n, uv, cuv, cvu, node_rc=rc, grid_shape=shape)
    # JSON edge i -> graph edge id (the graph numbers edges by sorted (u, v)).
    perm = graph.edge_id[graph.slots(uv[:, 0], uv[:, 1])]
    vis = d["visibility"]
    if not isinstance(vis, list) or len(vis) != n:
        fail(f"'visibility' must be a list with one list of edge indices per node ({n})")
    lists = []
    for i, row in enumerate(vis):
        if not isinstance(row, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in row):
            fail(f"visibility[{i}] must be a list of edge indices")
        if row and (min(row) < 0 or max(row) >= len(edges)):
            bad = next(x for x in row if not 0 <= x < len(edges))
            fail(f"visibility[{i}] names edge {bad}; edges are 0..{len(edges) - 1}")
        lists.append(perm[np.asarray(row, dtype=np.int64)] if row else np.empty(0, np.int64))
    visibility = Visibility.from_lists(graph, lists, meta=d.get("visibility_meta"))
    obstacles = []
    if not isinstance(d["obstacles"], list):
        fail("'obstacles' must be a list")
    for i, o in enumerate(d["obstacles"]):
        if not isinstance(o, dict) or "edges" not in o:
            fail(f"obstacles[{i}] must be an object with 'edges' and 'p'")
        es = o["edges"]
        if not isinstance(es, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in es):
            fail(f"obstacles[{i}].edges must be a list of edge indices")
        if es and (min(es) < 0 or max(es) >= len(edges)):
            bad = next(x for x in es if not 0 <= x < len(edges))
            fail(f"obstacles[{i}].edges names edge {bad}; edges are 0..{len(edges) - 1}")
        p = o.get("p", 0.5)
        if not isinstance(p, (int, float)) or isinstance(p, bool) or not 0 <= p <= 1:
            fail(f"obstacles[{i}].p = {p!r} must be a probability in [0, 1]")
        obstacles.append(Obstacle(perm[np.asarray(es, dtype=np.int64)] if es else np.empty(0, np.int64),
                                  float(p), dict(o.get("meta") or {})))
    for label in ("start", "goal"):
        v = d[label]
        if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v < n:
            fail(f"'{label}' = {v!r} is not a node id in 0..{n - 1}")
    if d["start"] == d["goal"]:
        fail(f"start and goal are the same node ({d['start']})")
    terrain = None
    if rc is not None and "heights" in d:
        terrain = _terrain_from_nodes(d, rc, shape, fail)
    return Scenario(graph, visibility, d["start"], d["goal"], tuple(obstacles), terrain,
                    str(d.get("name", "")), dict(d.get("meta") or {}))


def _terrain_from_nodes(d, rc, shape, fail):
    from .terrain import Terrain

    h = np.asarray(d["heights"], dtype=np.float64)
    if h.shape != (len(rc),) or not np.isfinite(h).all():
        fail("'heights' must hold one finite height per node")
    elev = np.asarray(d.get("elevation", d["heights"]), dtype=np.float64)
    grid_h = np.full(shape, np.nan)
    grid_e = np.full(shape, np.nan)
    grid_h[rc[:, 0], rc[:, 1]] = h
    grid_e[rc[:, 0], rc[:, 1]] = elev
    valid = np.zeros(shape, dtype=bool)
    valid[rc[:, 0], rc[:, 1]] = True
    hr = d.get("height_range")
    return Terrain(grid_h, valid, grid_e, tuple(d.get("cell_size", (1.0, 1.0))), d.get("transform"),
                   d.get("crs"), None if hr is None else tuple(hr), "scenario JSON")
