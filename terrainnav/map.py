"""`Map`: terrain + graph + visibility, saved as one ``.npz`` file.

The file holds plain arrays and one JSON metadata string (``meta``) with
``format`` and ``version``; it is read with ``allow_pickle=False``.  Written to
a temporary file and renamed, so a failed write leaves nothing behind.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_path
from .errors import InvalidMapError
from .graph import Graph
from .terrain import Terrain
from .visibility import Visibility

FORMAT = "terrainnav-map"
VERSION = 1

_TERRAIN = ("heights", "valid", "elevation")
_GRAPH = ("indptr", "indices", "cost", "edge_id", "edges", "node_rc")
_VIS = ("vis_indptr", "vis_indices")


@dataclass(frozen=True, eq=False)
class Map:
    """A terrain, its graph and (optionally) its visibility."""

    terrain: Terrain
    graph: Graph
    visibility: Visibility | None = None
    meta: dict = field(default_factory=dict)


def save_map(m: Map, path) -> None:
    """Write ``m`` to ``path`` (``.npz``) atomically."""
    t, g, v = m.terrain, m.graph, m.visibility
    arrays = {"heights": t.heights, "valid": t.valid, "elevation": t.elevation,
              "indptr": g.indptr, "indices": g.indices, "cost": g.cost, "edge_id": g.edge_id,
              "edges": g.edges, "node_rc": g.node_rc}
    meta = {
        "format": FORMAT, "version": VERSION,
        "terrain": {"cell_size": list(t.cell_size), "transform": None if t.transform is None else list(t.transform),
                    "crs": t.crs, "height_range": None if t.height_range is None else list(t.height_range),
                    "source": t.source, "meta": t.meta},
        "graph": {"grid_shape": list(g.grid_shape) if g.grid_shape else None},
        "visibility": None,
        "meta": m.meta,
    }
    if v is not None:
        mat = v.matrix()
        arrays["vis_indptr"] = mat.indptr.astype(np.int64)
        arrays["vis_indices"] = mat.indices.astype(np.int64)
        meta["visibility"] = v.meta
    arrays["meta"] = np.array(json.dumps(meta))
    with atomic_path(path, suffix=".npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)


def load_map(path) -> Map:
    """Read a map file written by :func:`save_map`; anything else raises InvalidMapError."""
    p = Path(path)
    if not p.is_file():
        raise InvalidMapError(f"{p}: no such map file")
    if not zipfile.is_zipfile(p):
        raise InvalidMapError(f"{p}: not a readable map file (not an .npz archive, or truncated); "
                              f"maps are made by 'terrainnav build-graph'")
    try:
        with np.load(p, allow_pickle=False) as z:
            files = set(z.files)
            if "meta" not in files:
                raise InvalidMapError(f"{p}: not a terrainnav map (no 'meta' entry)")
            meta = json.loads(str(z["meta"][()]))
            if not isinstance(meta, dict) or meta.get("format") != FORMAT:
                raise InvalidMapError(f"{p}: not a terrainnav map (format is {meta.get('format')!r})"
                                      if isinstance(meta, dict) else f"{p}: not a terrainnav map")
            if meta.get("version") != VERSION:
                raise InvalidMapError(f"{p}: unsupported map version {meta.get('version')!r}")
            need = set(_TERRAIN + _GRAPH) | (set(_VIS) if meta.get("visibility") is not None else set())
            missing = sorted(need - files)
            if missing:
                raise InvalidMapError(f"{p}: map file lacks {', '.join(missing)}")
            a = {k: z[k] for k in need}
    except InvalidMapError:
        raise
    except ValueError as err:  # pickled object arrays land here with allow_pickle=False
        raise InvalidMapError(f"{p}: not a terrainnav map ({err})") from err
    except (OSError, zipfile.BadZipFile, json.JSONDecodeError, KeyError, EOFError) as err:
        raise InvalidMapError(f"{p}: not a readable map file ({err})") from err
    try:
        tm = meta["terrain"]
        terrain = Terrain(a["heights"].astype(np.float64), a["valid"].astype(bool),
                          a["elevation"].astype(np.float64), tuple(tm["cell_size"]),
                          None if tm["transform"] is None else tuple(tm["transform"]), tm["crs"],
                          None if tm["height_range"] is None else tuple(tm["height_range"]),
                          tm.get("source", ""), dict(tm.get("meta") or {}))
        gs = meta["graph"]["grid_shape"]
        graph = Graph(a["indptr"].astype(np.int64), a["indices"].astype(np.int64), a["cost"].astype(np.float64),
                      a["edge_id"].astype(np.int64), a["edges"].astype(np.int64).reshape(-1, 2),
                      a["node_rc"].astype(np.int64).reshape(-1, 2), None if gs is None else tuple(gs))
        vis = None
        if meta.get("visibility") is not None:
            vis = Visibility.from_csr(graph, a["vis_indptr"], a["vis_indices"], include_incident=False,
                                      meta=meta["visibility"])
    except InvalidMapError:
        raise
    except (ValueError, TypeError, KeyError, IndexError) as err:
        raise InvalidMapError(f"{p}: map arrays are inconsistent: {err}") from err
    if graph.grid_shape is not None and graph.grid_shape != terrain.shape:
        raise InvalidMapError(f"{p}: graph grid {graph.grid_shape} does not match terrain {terrain.shape}")
    return Map(terrain, graph, vis, dict(meta.get("meta") or {}))
