"""Edge utility, observation reward and path reward (paper §IV-B, IV-C).

- :func:`edge_utility`: ``U(e) = sum over counted tree paths P at depth i
  containing e of 1 / (n**i * (r + 1))`` (``normalization="paper"``) or
  ``1 / (n**i * r)`` (``"code"``, the authors' code).
- :func:`observation_reward`: ``R_obs(P)`` = sum over the nodes of ``P`` but
  the last of ``U(e)`` for each ``e`` in ``vis(node)`` not yet observed, where
  "observed" means seen by the agent before (``observed``) or at an earlier
  node of ``P``; no edge is ever counted twice.  The last node is left out
  because the agent plans from it again (or has arrived).
- :func:`path_reward`: ``R(P) = lam * R_obs(P) - cost(P)``.

Why ``U(e)`` is in ``[0, 1]`` with the paper's normalisation: a tree path is
a shortest path, hence simple, so it holds ``e`` at most once; depth ``i`` has
at most ``n**i`` records, so depth ``i`` adds at most ``n**i / (n**i (r+1)) =
1/(r+1)``; the ``r + 1`` depths ``0..r`` add at most 1.  With the code's
``n**i * r`` the same bound is ``(r + 1) / r``: an edge on every tree path (a
bridge) gets exactly that, > 1.
"""

from __future__ import annotations

import numpy as np

from .._kernels import reward as _reward
from .._validation import check_finite_nonneg
from ..errors import InvalidParameterError, NodeNotFound
from .pathtree import PathTree

NORMALIZATIONS = ("paper", "code")

#: The paper's choices (the default everywhere).
PAPER_DEFAULTS = {"obstacle": "between", "keep_duplicates": True, "normalization": "paper"}
#: The authors' code's choices (which produced the paper's tables).
AUTHORS_CODE = {"obstacle": "touching", "keep_duplicates": False, "normalization": "code"}
#: Named presets, as accepted by ``RewardAgent(preset=...)`` and ``--preset``.
PRESETS = {"paper": PAPER_DEFAULTS, "code": AUTHORS_CODE}


def edge_utility(tree: PathTree, *, n=None, r=None, normalization="paper") -> np.ndarray:
    """Utility of every undirected edge from a sampled path tree.

    Parameters
    ----------
    tree : PathTree
        From :func:`~terrainnav.planning.sampling.short_diverse_paths`.
        Records without a path never count; duplicates count unless the tree
        was sampled with ``keep_duplicates=False``.
    n, r : int, optional
        Override the tree's own ``n`` and ``r`` in the normalisation.
    normalization : {"paper", "code"}
        ``1 / (n**i (r+1))`` (paper, U in [0, 1]) or ``1 / (n**i r)`` (authors' code).

    Returns
    -------
    ndarray of float64, shape (n_edges,)

    Examples
    --------
    >>> import numpy as np
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.planning.sampling import short_diverse_paths
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])  # a bridge path
    >>> t = short_diverse_paths(g, 0, 2, n=1, r=2, m=0, rng=np.random.default_rng(0))
    >>> edge_utility(t).tolist(), edge_utility(t, normalization="code").tolist()
    ([1.0, 1.0], [1.5, 1.5])
    """
    if normalization not in NORMALIZATIONS:
        raise InvalidParameterError(f"normalization must be one of {NORMALIZATIONS}, got {normalization!r}")
    n = tree.n if n is None else int(n)
    r = tree.r if r is None else int(r)
    denom = (r + 1) if normalization == "paper" else r
    counted = tree.counted()
    weight = np.where(counted, 1.0 / (float(n) ** tree.depth * denom), 0.0)
    lengths = np.diff(tree.ptr)
    rec = np.repeat(np.arange(len(tree)), lengths)
    sel = (tree.path_edges >= 0) & counted[rec]
    return np.bincount(tree.path_edges[sel], weights=weight[rec[sel]], minlength=tree.n_edges)


class UtilityView:
    """``vis(v)`` restricted to the edges of positive utility, as CSR rows for the reward kernel.

    Only the rows of the nodes a reward is asked for are fetched, through the
    visibility's ``targets``/``seen`` interface (so an on-demand visibility
    tests only those observers against those edges); they are cached for the
    view's lifetime, one mission.
    """

    def __init__(self, visibility, utility):
        self.visibility = visibility
        self.utility = np.ascontiguousarray(utility, dtype=np.float64)
        if self.utility.shape != (visibility.n_edges,):
            raise InvalidParameterError(f"utility must have one value per edge ({visibility.n_edges}), "
                                        f"got shape {self.utility.shape}")
        self.keep = self.utility != 0
        self.targets = visibility.targets(self.keep)

    def csr_for(self, nodes):
        """``(indptr, indices, node_row)`` covering every node in ``nodes``."""
        uniq = np.unique(nodes)
        node_row = np.full(self.visibility.n_nodes, -1, dtype=np.int64)
        node_row[uniq] = np.arange(len(uniq))
        indptr, indices = self.visibility.seen(uniq, self.targets)
        return indptr, indices, node_row

    def rewards(self, ptr, nodes, observed) -> np.ndarray:
        """Observation reward of each path ``nodes[ptr[i]:ptr[i+1]]``."""
        ptr = np.ascontiguousarray(ptr, dtype=np.int64)
        nodes = np.ascontiguousarray(nodes, dtype=np.int64)
        observed = _observed(observed, self.visibility.n_edges)
        indptr, indices, node_row = self.csr_for(nodes)
        out = np.empty(len(ptr) - 1, dtype=np.float64)
        seen = np.full(self.visibility.n_edges, -1, dtype=np.int64)
        _reward.observation_rewards_kernel(indptr, indices, node_row, ptr, nodes, self.utility, observed, seen, out)
        return out


def _observed(observed, n_edges):
    if observed is None:
        return np.zeros(n_edges, dtype=bool)
    o = np.asarray(observed)
    if o.dtype != bool or o.shape != (n_edges,):
        raise InvalidParameterError(f"observed must be a bool array of shape ({n_edges},), got {o.dtype} {o.shape}")
    return np.ascontiguousarray(o)


def _path(path, n_nodes):
    p = np.asarray(path, dtype=np.int64).ravel()
    if len(p) == 0:
        raise InvalidParameterError("path is empty")
    if p.min() < 0 or p.max() >= n_nodes:
        raise NodeNotFound(f"path holds a node outside 0..{n_nodes - 1}")
    return p


def observation_reward(path, visibility, utility, observed=None) -> float:
    """``R_obs(path)``: utility newly observed along ``path`` (its last node excluded).

    Parameters
    ----------
    path : sequence of int
        Node ids.
    visibility : Visibility
    utility : ndarray of float64, shape (n_edges,)
    observed : ndarray of bool, shape (n_edges,), optional
        Edges the agent has already observed (they earn nothing).

    Examples
    --------
    >>> import numpy as np
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    >>> vis = Visibility.incident_only(g)
    >>> u = np.array([0.5, 0.25])
    >>> observation_reward([0, 1, 2], vis, u)  # node 0 sees e0; node 1 sees e0 (again) and e1
    0.75
    >>> observation_reward([0, 1, 2], vis, u, observed=np.array([True, False]))
    0.25
    """
    p = _path(path, visibility.n_nodes)
    view = UtilityView(visibility, utility)  # only this path's rows
    return float(view.rewards(np.array([0, len(p)]), p, observed)[0])


def node_rewards(path, visibility, utility, observed=None) -> np.ndarray:
    """Marginal observation reward of each node of ``path`` (0 at the last node).

    ``node_rewards(...).sum() == observation_reward(...)``.

    >>> import numpy as np
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    >>> node_rewards([0, 1, 2], Visibility.incident_only(g), np.array([0.5, 0.25])).tolist()
    [0.5, 0.25, 0.0]
    """
    p = _path(path, visibility.n_nodes)
    u = np.asarray(utility, dtype=np.float64)
    seen = _observed(observed, visibility.n_edges).copy()
    out = np.zeros(len(p))
    for j, v in enumerate(p[:-1].tolist()):
        row = visibility.row(v)
        new = row[~seen[row]]
        seen[new] = True
        out[j] = float(u[new].sum())
    return out


def path_reward(path, graph, visibility, utility, lam, observed=None) -> float:
    """``R(P) = lam * R_obs(P) - cost(P)``.

    >>> import numpy as np
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0])
    >>> path_reward([0, 1, 2], g, Visibility.incident_only(g), np.array([0.5, 0.25]), lam=2.0)
    -0.5
    """
    lam = check_lambda(lam)
    return lam * observation_reward(path, visibility, utility, observed) - graph.path_cost(path)


def check_lambda(lam) -> float:
    """``lam`` as a finite float >= 0."""
    return check_finite_nonneg(lam, "lambda")
