"""The sampled path tree as flat arrays (:class:`PathTree`), and one record of it (:class:`TreeRecord`).

:func:`terrainnav.planning.sampling.short_diverse_paths` builds them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TreeRecord:
    """One node of a sampled path tree.

    ``path`` is None when the obstacles cut the goal off.  ``centre`` is the
    centre of this record's own virtual obstacle (None at the root) and
    ``removed`` the undirected edges that obstacle switches off (the record's
    graph also lacks every ancestor's ``removed``).  ``duplicate`` is True when
    the path equals an earlier record's.
    """

    index: int
    depth: int
    parent: int
    path: np.ndarray | None
    cost: float
    centre: int | None
    removed: np.ndarray
    duplicate: bool


@dataclass(frozen=True, eq=False)
class PathTree:
    """The short-diverse-path tree, as flat arrays (records in breadth-first order).

    Attributes
    ----------
    depth, parent, centre, status : ndarray of int64, shape (T,)
        Per record: depth, parent record (-1 at the root), own obstacle centre
        (-1 at the root), status (0 path, 1 no path, 2 duplicate path).
    cost : ndarray of float64, shape (T,)
        Path cost (``inf`` without a path).
    ptr, nodes : ndarray of int64
        Record ``i``'s path is ``nodes[ptr[i]:ptr[i + 1]]``.
    path_edges : ndarray of int64, like ``nodes``
        The undirected edge entering each path node (-1 at a path's first node).
    obst_ptr, obst_edges : ndarray of int64
        Record ``i``'s own removed edges are ``obst_edges[obst_ptr[i]:obst_ptr[i + 1]]``.
    start, goal, n, r, m, obstacle, keep_duplicates :
        How the tree was sampled.
    n_edges : int
        Undirected edges of the graph it was sampled on.
    pops : int
        Heap pops of all its searches, the distance field's included (a
        machine-independent work measure).
    field_ms, search_ms : float
        Wall milliseconds spent on the distance field (the A* heuristic: one
        reverse Dijkstra from the goal; about 0 when the graph's last field,
        same goal and known graph, was reused) and on the tree's own searches.
    """

    depth: np.ndarray
    parent: np.ndarray
    centre: np.ndarray
    status: np.ndarray
    cost: np.ndarray
    ptr: np.ndarray
    nodes: np.ndarray
    path_edges: np.ndarray
    obst_ptr: np.ndarray
    obst_edges: np.ndarray
    start: int
    goal: int
    n: int
    r: int
    m: int
    obstacle: str
    keep_duplicates: bool
    n_edges: int
    pops: int = 0
    field_ms: float = 0.0
    search_ms: float = 0.0

    def __len__(self):
        return len(self.depth)

    def __bool__(self):
        """True when the root has a path (the goal is reachable)."""
        return bool(len(self.status) and self.status[0] != 1)

    def path(self, i) -> np.ndarray | None:
        """Record ``i``'s path (None when it has none)."""
        if self.status[i] == 1:
            return None
        return self.nodes[self.ptr[i]:self.ptr[i + 1]]

    def counted(self) -> np.ndarray:
        """Bool (T,): records whose path counts for utility and as a candidate.

        Records with a path; duplicates only when ``keep_duplicates``.
        """
        s = self.status
        return (s == 0) | ((s == 2) & self.keep_duplicates)

    def removed_edges(self, i) -> np.ndarray:
        """Every undirected edge switched off in record ``i``'s graph (its own and its ancestors')."""
        parts = []
        while i > 0:
            parts.append(self.obst_edges[self.obst_ptr[i]:self.obst_ptr[i + 1]])
            i = int(self.parent[i])
        return np.unique(np.concatenate(parts)) if parts else np.empty(0, np.int64)

    @property
    def records(self) -> list:
        """The records as :class:`TreeRecord` objects (built on demand)."""
        out = []
        for i in range(len(self)):
            p = self.path(i)
            out.append(TreeRecord(i, int(self.depth[i]), int(self.parent[i]), p, float(self.cost[i]),
                                  None if self.centre[i] < 0 else int(self.centre[i]),
                                  self.obst_edges[self.obst_ptr[i]:self.obst_ptr[i + 1]],
                                  bool(self.status[i] == 2)))
        return out

    def __repr__(self):
        return (f"PathTree({len(self)} records, {int((self.status != 1).sum())} with a path, "
                f"n={self.n}, r={self.r}, m={self.m}, {self.obstacle})")
