"""The Visibility container and atomic output helpers."""

import numpy as np
import pytest

from terrainnav._io import atomic_open
from terrainnav.graph import grid_graph
from terrainnav.terrain import Terrain
from terrainnav.visibility import Visibility, incident_matrix


@pytest.fixture
def g():
    return grid_graph(Terrain.from_array(np.arange(9.0).reshape(3, 3)), 4)


def test_incident_edges_always_included(g):
    v = Visibility.from_lists(g, [[] for _ in range(g.n_nodes)])
    for u in range(g.n_nodes):
        assert set(v.row(u)) == set(g.incident_edges(u))
    assert v.counts().tolist() == [len(g.neighbors(u)) for u in range(g.n_nodes)]


def test_lazy_equals_eager_and_caches(g):
    calls = []

    def row_fn(u):
        calls.append(u)
        return np.array([0, u % g.n_edges]) if u else np.array([], np.int64)

    lazy = Visibility(g.n_nodes, g.n_edges, row_fn=row_fn)
    assert lazy.is_lazy
    lazy.row(4); lazy.row(4)
    assert calls == [4]
    eager = Visibility(g.n_nodes, g.n_edges, matrix=lazy.matrix())
    for u in range(g.n_nodes):
        np.testing.assert_array_equal(lazy.row(u), eager.row(u))


def test_bad_lists_are_refused(g):
    with pytest.raises(ValueError, match="names an edge"):
        Visibility.from_lists(g, [[99]] + [[] for _ in range(g.n_nodes - 1)])
    with pytest.raises(ValueError, match="lists for"):
        Visibility.from_lists(g, [[]])
    assert incident_matrix(g).sum() == 2 * g.n_edges


def test_atomic_open_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write("partial")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_output_gets_umask_permissions(tmp_path):
    import os

    target = tmp_path / "shared.txt"
    umask = os.umask(0o022)
    try:
        with atomic_open(target) as fh:
            fh.write("x")
    finally:
        os.umask(umask)
    assert (target.stat().st_mode & 0o777) == 0o644
