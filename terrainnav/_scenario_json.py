"""Reading scenario JSON: the file boundary and one check per field.

:func:`load` and :func:`from_dict` turn whatever goes wrong (a special file, a
map archive, bytes that are not UTF-8, JSON nested too deeply, a field of the
wrong kind, size or range; for version 2, a referenced map that is missing,
changed or broken) into one :class:`~terrainnav.errors.InvalidScenarioError`
line naming the file and the field.  The field checks (``check_*``) take a
``fail(msg)`` callable, so other readers of scenario-like documents reuse them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _fields as F
from ._io import read_json
from ._validation import short_repr
from .errors import BudgetExceeded, InvalidParameterError, InvalidScenarioError, TerrainNavError
from .graph import Graph
from .scenario import FORMAT, MAX_WAYPOINTS, READ_VERSIONS, Obstacle, Scenario, check_stops
from .visibility import Visibility


def load(path) -> Scenario:
    """The scenario in the JSON file ``path`` (see :meth:`Scenario.load`)."""
    src = str(Path(path))
    folder = Path(path).parent
    return _guarded(lambda: _from_dict(read_json(path, "scenario", InvalidScenarioError), src, folder), src)


def from_dict(d, source: str = "scenario", folder=None) -> Scenario:
    """The scenario a parsed JSON document describes (see :meth:`Scenario.from_dict`);
    a version 2 document's relative map path is read from ``folder`` (default: here)."""
    return _guarded(lambda: _from_dict(d, source, Path("." if folder is None else folder)), source)


def _guarded(fn, src):
    """Run ``fn``; whatever escapes becomes one InvalidScenarioError line naming ``src``."""
    try:
        return fn()
    except (InvalidScenarioError, BudgetExceeded):
        raise
    except RecursionError as err:
        raise InvalidScenarioError(f"{src}: the JSON is nested too deeply") from err
    except MemoryError as err:
        raise InvalidScenarioError(f"{src}: not enough memory to read the scenario") from err
    except TerrainNavError as err:
        raise InvalidScenarioError(f"{src}: {_msg(err)}") from err
    except Exception as err:  # noqa: BLE001 - hostile input must never surface as a traceback
        raise InvalidScenarioError(f"{src}: not a valid scenario ({type(err).__name__}: {_msg(err)})") from err


def _msg(err, limit=200) -> str:
    m = " ".join(str(err).split())
    return m if len(m) <= limit else m[:limit - 3] + "..."


# -- scenario JSON, field by field ----------------------------------------------
# Each check takes ``fail(msg)``, which raises with the file name in front.
def check_header(d, fail) -> None:
    """The top level is an object with this format and version."""
    if not isinstance(d, dict):
        fail("top level must be a JSON object")
    if d.get("format") != FORMAT:
        fail(f"'format' must be {FORMAT!r}, got {short_repr(d.get('format'))}")
    v = d.get("version")
    if not F.is_int(v) or v not in READ_VERSIONS:
        fail(f"unsupported version {short_repr(v)} (this terrainnav reads versions "
             f"{', '.join(map(str, READ_VERSIONS))})")


def check_object(d, key, fail) -> dict:
    """``d[key]`` as a dict: absent or null gives ``{}``, anything but an object fails."""
    v = d.get(key)
    if v is None:
        return {}
    if not isinstance(v, dict):
        fail(f"'{key}' must be a JSON object, got {short_repr(v, 30)}")
    return dict(v)


def check_endpoints(d, n, fail) -> tuple:
    """``(start, goal)``: different node ids in ``0..n-1``."""
    for label in ("start", "goal"):
        v = d[label]
        if not F.is_int(v) or not 0 <= v < n:
            fail(f"'{label}' = {short_repr(v)} is not a node id in 0..{n - 1}")
    if d["start"] == d["goal"]:
        fail(f"start and goal are the same node ({d['start']})")
    return int(d["start"]), int(d["goal"])


def check_waypoints(d, n, fail) -> tuple:
    """``waypoints`` (absent or null: none): a list of at most ``MAX_WAYPOINTS`` node ids in ``0..n-1``."""
    w = d.get("waypoints")
    if w is None:
        return ()
    if not isinstance(w, list) or not all(F.is_int(v) for v in w):
        fail("'waypoints' must be a list of node ids")
    if len(w) > MAX_WAYPOINTS:
        fail(f"'waypoints' holds {len(w)} nodes; a scenario takes at most {MAX_WAYPOINTS}")
    for i, v in enumerate(w):
        if not 0 <= v < n:
            fail(f"waypoints[{i}] = {short_repr(v)} is not a node id in 0..{n - 1}")
    return tuple(int(v) for v in w)


def check_scenario_stops(start, waypoints, goal, graph, terrain, fail) -> None:
    """No stop equal to its neighbour, none on a nodata cell (:func:`~terrainnav.scenario.check_stops`)."""
    try:
        check_stops((start, *waypoints, goal), graph, terrain)
    except InvalidScenarioError as err:
        fail(str(err))


def check_name(d, fail) -> str:
    """``name`` (absent or null: empty) as a string."""
    name = d.get("name", "")
    if name is None:
        return ""
    if not isinstance(name, str):
        fail(f"'name' must be a string, got {short_repr(name, 30)}")
    return name


def _edge_list(x, where, n_edges, fail) -> list:
    if not isinstance(x, list) or not all(F.is_int(e) for e in x):
        fail(f"{where} must be a list of edge indices")
    if x and (min(x) < 0 or max(x) >= n_edges):
        bad = next(e for e in x if not 0 <= e < n_edges)
        fail(f"{where} names edge {short_repr(bad)}; edges are 0..{n_edges - 1}")
    return x


def check_obstacles(items, n_edges, fail, perm=None) -> tuple:
    """Obstacles from their JSON list; edge ``i`` of the file is graph edge ``perm[i]``."""
    if not isinstance(items, list):
        fail("'obstacles' must be a list")
    out = []
    for i, o in enumerate(items):
        if not isinstance(o, dict) or "edges" not in o:
            fail(f"obstacles[{i}] must be an object with 'edges' and 'p'")
        es = np.asarray(_edge_list(o["edges"], f"obstacles[{i}].edges", n_edges, fail), dtype=np.int64)
        p = o.get("p", 0.5)
        if not F.is_number(p) or not 0 <= p <= 1:
            fail(f"obstacles[{i}].p = {short_repr(p)} must be a probability in [0, 1]")
        meta = check_object(o, "meta", lambda m, i=i: fail(f"obstacles[{i}].{m}"))
        out.append(Obstacle(es if perm is None else perm[es], float(p), meta))
    return tuple(out)


def _graph_of(d, fail):
    """The graph of ``n_nodes``/``edges``/``coords``/``grid_shape``, and JSON edge -> graph edge."""
    n = d["n_nodes"]
    if not F.is_int(n) or n < 2:
        fail(f"'n_nodes' must be an integer >= 2, got {short_repr(n)}")
    vis = d["visibility"]
    if not isinstance(vis, list) or len(vis) != n:  # bounds n by the file's own size
        fail(f"'visibility' must be a list with one list of edge indices per node ({short_repr(n)})")
    edges = d["edges"]
    if not isinstance(edges, list) or not edges:
        fail("'edges' must be a non-empty list of [u, v, cost_uv, cost_vu]")
    uv = np.empty((len(edges), 2), dtype=np.int64)
    cost = np.empty((len(edges), 2), dtype=np.float64)
    seen = set()
    for i, e in enumerate(edges):
        if not (isinstance(e, list) and len(e) == 4):
            fail(f"edges[{i}] must be [u, v, cost_uv, cost_vu]")
        u, v, a, b = e
        for name, x in (("u", u), ("v", v)):
            if not F.is_int(x) or not 0 <= x < n:
                fail(f"edges[{i}]: {name} = {short_repr(x)} is not a node id in 0..{n - 1}")
        if u == v:
            fail(f"edges[{i}] is a self-loop at node {u}")
        for j, name, x in ((0, "cost_uv", a), (1, "cost_vu", b)):
            try:
                cost[i, j] = F.json_float(x, name, positive=True)
            except InvalidParameterError:
                fail(f"edges[{i}]: {name} = {short_repr(x)} must be a finite number > 0")
        key = (min(u, v), max(u, v))
        if key in seen:
            fail(f"edges[{i}] repeats edge {key[0]}-{key[1]}")
        seen.add(key)
        uv[i] = u, v
    rc = shape = None
    if "coords" in d:
        rc = F.json_array(d["coords"], "'coords'", "int", (n, 2))
        if d.get("grid_shape") is not None:
            shape = F.check_grid_shape(d["grid_shape"], "'grid_shape'")
        else:
            shape = F.check_grid_shape([int(rc[:, 0].max()) + 1, int(rc[:, 1].max()) + 1],
                                       "the grid of 'coords'")
        F.check_node_cells(rc, shape, "coords")
    elif d.get("grid_shape") is not None:
        fail("'grid_shape' needs 'coords' (the cell of each node)")
    graph = Graph.from_edges(n, uv, cost[:, 0], cost[:, 1], node_rc=rc, grid_shape=shape)
    return graph, graph.edge_id[graph.slots(uv[:, 0], uv[:, 1])]


def _from_dict(d, src: str, folder: Path) -> Scenario:
    def fail(msg):
        raise InvalidScenarioError(f"{src}: {msg}")

    check_header(d, fail)
    if d["version"] == 2:
        from ._scenario_map import from_map_dict

        return from_map_dict(d, src, folder, fail)
    for key in ("n_nodes", "edges", "visibility", "start", "goal", "obstacles"):
        if key not in d:
            fail(f"missing field {key!r}")
    try:
        graph, perm = _graph_of(d, fail)
        n, n_json = graph.n_nodes, len(d["edges"])
        lists = []
        for i, row in enumerate(d["visibility"]):
            row = _edge_list(row, f"visibility[{i}]", n_json, fail)
            lists.append(perm[np.asarray(row, dtype=np.int64)] if row else np.empty(0, np.int64))
        visibility = Visibility.from_lists(graph, lists, meta=check_object(d, "visibility_meta", fail))
        obstacles = check_obstacles(d["obstacles"], n_json, fail, perm)
        start, goal = check_endpoints(d, n, fail)
        waypoints = check_waypoints(d, n, fail)
        name = check_name(d, fail)
        meta = check_object(d, "meta", fail)
        terrain = _terrain_from_nodes(d, graph, fail)
        check_scenario_stops(start, waypoints, goal, graph, terrain, fail)
    except BudgetExceeded as err:
        raise BudgetExceeded(f"{src}: {err}") from None
    except InvalidParameterError as err:
        fail(_msg(err))
    return Scenario(graph, visibility, start, goal, obstacles, terrain, name, meta, waypoints)


_TERRAIN_FIELDS = ("heights", "elevation", "cell_size", "crs", "transform", "height_range")


def _terrain_from_nodes(d, graph, fail):
    """The Terrain of the per-node ``heights`` (None without them); every terrain field is
    checked when present, with or without ``heights``."""
    from .terrain import Terrain

    rc, n = graph.node_rc, graph.n_nodes
    present = [k for k in _TERRAIN_FIELDS if d.get(k) is not None]
    if present and rc is None:
        fail(f"{present[0]!r} needs 'coords' (the cell of each node)")
    h = None if d.get("heights") is None else F.json_array(d["heights"], "'heights'", "float", (n,))
    elev = None if d.get("elevation") is None else F.json_array(d["elevation"], "'elevation'", "float", (n,))
    cell = F.check_cell_size(d["cell_size"], "'cell_size'") if d.get("cell_size") is not None else (1.0, 1.0)
    transform = F.check_transform(d.get("transform"), "'transform'")
    crs = F.check_crs(d.get("crs"), "'crs'")
    hr = F.check_height_range(d.get("height_range"), "'height_range'")
    if h is None:
        if elev is not None:
            fail("'elevation' needs 'heights'")
        return None
    shape = graph.grid_shape
    r, c = rc[:, 0], rc[:, 1]
    grid_h = np.full(shape, np.nan)
    grid_e = np.full(shape, np.nan)
    grid_h[r, c] = h
    grid_e[r, c] = h if elev is None else elev
    valid = np.zeros(shape, dtype=bool)
    valid[r, c] = True
    return Terrain(grid_h, valid, grid_e, cell, transform, crs, hr, "scenario JSON")
