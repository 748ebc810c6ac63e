"""The tree kernel against a plain, record-by-record Python version of the same sampler.

The reference below is the algorithm written out directly: every record's
search is a textbook binary-heap A* (entries swapped, stale ones skipped) over
a set of usable edges, solved the moment the record is created.  The kernel
solves a level at a time, in chunks, serially or in parallel, with stamped
arc blocking and a hole-moving heap; it must give the very same tree: the
same paths in the same order, the same costs, obstacles and heap pops.
"""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from terrainnav._kernels import search as _search
from terrainnav._kernels import tree as _tree
from terrainnav.graph import Graph, grid_graph
from terrainnav.planning.sampling import (reverse_costs, short_diverse_paths, shortest_distances,
                                          shortest_path, tree_size)
from terrainnav.terrain import Terrain

M64 = (1 << 64) - 1
FIELDS = ("depth", "parent", "centre", "status", "cost", "ptr", "nodes", "path_edges", "obst_ptr",
          "obst_edges", "pops")


def ref_search(g, usable, cost, source, target, heur):
    """Binary-heap Dijkstra / A* (``heur`` None: Dijkstra); returns (dist, pred slot, pops)."""
    keys, nodes = [], []

    def push(key, node):
        keys.append(key)
        nodes.append(node)
        i = len(keys) - 1
        while i > 0:
            p = (i - 1) // 2
            if keys[p] <= keys[i]:
                break
            keys[p], keys[i] = keys[i], keys[p]
            nodes[p], nodes[i] = nodes[i], nodes[p]
            i = p

    def pop():
        key, node = keys[0], nodes[0]
        keys[0], nodes[0] = keys[-1], nodes[-1]
        keys.pop()
        nodes.pop()
        i, size = 0, len(keys)
        while 2 * i + 1 < size:
            c = 2 * i + 1
            if c + 1 < size and keys[c + 1] < keys[c]:
                c += 1
            if keys[i] <= keys[c]:
                break
            keys[c], keys[i] = keys[i], keys[c]
            nodes[c], nodes[i] = nodes[i], nodes[c]
            i = c
        return key, node

    h = (lambda v: 0.0) if heur is None else (lambda v: heur[v])
    dist = {source: 0.0}
    pred = {source: -1}
    pops = 0
    push(h(source), source)
    while keys:
        key, u = pop()
        if key > dist[u] + h(u):
            continue
        pops += 1
        if u == target:
            break
        for k in range(g.indptr[u], g.indptr[u + 1]):
            if not usable[g.edge_id[k]]:
                continue
            w = int(g.indices[k])
            nd = dist[u] + cost[k]
            if nd < dist.get(w, math.inf):
                dist[w] = nd
                pred[w] = k
                if h(w) == math.inf:
                    continue
                push(nd + h(w), w)
    return dist, pred, pops


def ref_hops(g, sources, m):
    hop = {}
    queue = []
    for s in sources:
        if s not in hop:
            hop[s] = 0
            queue.append(s)
    head = 0
    while head < len(queue):
        u = queue[head]
        head += 1
        if hop[u] >= m:
            continue
        for w in g.indices[g.indptr[u]:g.indptr[u + 1]].tolist():
            if w not in hop:
                hop[w] = hop[u] + 1
                queue.append(w)
    return queue


def splitmix(state):
    z = (state[0] + 0x9E3779B97F4A7C15) & M64
    state[0] = z
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    z ^= z >> 31
    return float(z >> 11) * (1.0 / 9007199254740992.0)


def ref_tree(g, start, goal, n, r, m, touching, keep, use_heur, seed, open_mask):
    """The sampler record by record: (records as dicts, total pops)."""
    open_mask = np.asarray(open_mask, bool)
    heur, pops = None, 0
    if use_heur:
        dist, _, pops = ref_search(g, open_mask, reverse_costs(g), goal, -1, None)
        heur = np.full(g.n_nodes, math.inf)
        for v, d in dist.items():
            heur[v] = d
    near = set(ref_hops(g, [start, goal], m))
    state = [seed]

    def solve(removed, h):
        usable = open_mask.copy()
        usable[list(removed)] = False
        dist, pred, p = ref_search(g, usable, g.cost, start, goal, h)
        if goal not in dist:
            return None, math.inf, None, p
        path, edges, v = [goal], [], goal
        while v != start:
            k = pred[v]
            edges.append(int(g.edge_id[k]))
            v = int(np.searchsorted(g.indptr, k, side="right") - 1)
            path.append(v)
        return path[::-1], dist[goal], [-1] + edges[::-1], p

    path, cost, edges, p = solve([], None)
    pops += p
    recs = [dict(depth=0, parent=-1, centre=-1, path=path, cost=cost, edges=edges, own=[],
                 status=1 if path is None else 0)]
    head = 0
    while path is not None and head < len(recs):
        i = head
        head += 1
        rec = recs[i]
        if (rec["status"] != 0 and not (rec["status"] == 2 and keep)) or rec["depth"] >= r:
            continue
        cand = [v for v in rec["path"] if v not in near]
        k_take = min(n, len(cand))
        for t in range(k_take):
            j = min(t + int(splitmix(state) * (len(cand) - t)), len(cand) - 1)
            cand[t], cand[j] = cand[j], cand[t]
        for c in cand[:k_take]:
            ball = ref_hops(g, [c], m)
            inside = set(ball)
            own = []
            for u in ball:
                for kk in range(g.indptr[u], g.indptr[u + 1]):
                    w = int(g.indices[kk])
                    if (touching or w in inside) and not (w in inside and w < u):
                        own.append(int(g.edge_id[kk]))
            removed, a = list(own), i
            while a > 0:
                removed += recs[a]["own"]
                a = recs[a]["parent"]
            cpath, ccost, cedges, p = solve(removed, heur)
            pops += p
            status = 1
            if cpath is not None:
                status = 2 if any(q["status"] == 0 and q["path"] == cpath for q in recs) else 0
            recs.append(dict(depth=rec["depth"] + 1, parent=i, centre=c, path=cpath, cost=ccost,
                             edges=cedges, own=own, status=status))
    return recs, pops


def as_arrays(recs, pops):
    paths = [r["path"] or [] for r in recs]
    edges = [r["edges"] or [] for r in recs]
    owns = [r["own"] for r in recs]
    return dict(depth=[r["depth"] for r in recs], parent=[r["parent"] for r in recs],
                centre=[r["centre"] for r in recs], status=[r["status"] for r in recs],
                cost=[r["cost"] for r in recs], ptr=np.cumsum([0] + [len(p) for p in paths]),
                nodes=sum(paths, []), path_edges=sum(edges, []),
                obst_ptr=np.cumsum([0] + [len(o) for o in owns]), obst_edges=sum(owns, []), pops=pops)


def random_grid(seed, h, w, conn):
    rng = np.random.default_rng(seed)
    return grid_graph(Terrain.from_array(rng.random((h, w)) * 30, height_range=(0, 10)), conn)


def kernel_tree(g, start, goal, n, r, m, touching, keep, use_heur, seed, mask, parallel, chunks):
    heur = np.zeros(0)
    if use_heur:
        heur = shortest_distances(g, goal, open_mask=mask, reverse=True)
    parts = [_search.new_workspace(g.n_nodes, g.n_arcs) for _ in range(chunks)]
    ws = tuple(np.stack(a) for a in zip(*parts))
    return _tree.sample_tree_kernel(g.indptr, g.indices, g.cost, g.edge_id, g.tails, mask, heur, start, goal,
                                    n, r, m, touching, keep, use_heur, np.uint64(seed), tree_size(n, r),
                                    parallel, *ws, _search.reverse_costs(g.indptr, g.indices, g.cost), False,
                                    np.uint64(0))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 31), h=st.integers(2, 6), w=st.integers(3, 7), conn=st.sampled_from([4, 8]),
       density=st.floats(0.6, 1.0), n=st.integers(1, 4), r=st.integers(1, 3), m=st.integers(0, 2),
       obstacle=st.sampled_from(["between", "touching"]), keep=st.booleans(), heuristic=st.booleans())
def test_kernel_tree_equals_the_record_by_record_reference(seed, h, w, conn, density, n, r, m, obstacle, keep,
                                                           heuristic):
    g = random_grid(seed, h, w, conn)
    rng = np.random.default_rng(seed)
    mask = rng.random(g.n_edges) < density
    start, goal = (int(x) for x in rng.choice(g.n_nodes, 2, replace=False))
    t = short_diverse_paths(g, start, goal, n=n, r=r, m=m, rng=np.random.default_rng(seed), obstacle=obstacle,
                            keep_duplicates=keep, open_mask=mask, heuristic=heuristic)
    tree_seed = int(np.random.default_rng(seed).integers(0, 2 ** 63, dtype=np.int64))
    want = as_arrays(*ref_tree(g, start, goal, n, r, m, obstacle == "touching", keep, heuristic, tree_seed, mask))
    if not t:
        assert want["status"] == [1] and len(t) == 1
        return
    par = short_diverse_paths(g, start, goal, n=n, r=r, m=m, rng=np.random.default_rng(seed), obstacle=obstacle,
                              keep_duplicates=keep, open_mask=mask, heuristic=heuristic, parallel=True)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(t, f), want[f], err_msg=f)
        np.testing.assert_array_equal(getattr(par, f), want[f], err_msg=f)
    assert t.field_ms >= 0 and t.search_ms >= 0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31), h=st.integers(2, 7), w=st.integers(3, 8), n=st.integers(1, 4),
       r=st.integers(1, 3), m=st.integers(0, 2), touching=st.booleans(), keep=st.booleans(),
       heuristic=st.booleans(), chunks=st.integers(2, 5))
def test_parallel_chunks_give_the_serial_tree(seed, h, w, n, r, m, touching, keep, heuristic, chunks):
    g = random_grid(seed, h, w, 8)
    mask = np.random.default_rng(seed).random(g.n_edges) < 0.9
    args = (g, 0, g.n_nodes - 1, n, r, m, touching, keep, heuristic, seed, mask)
    one = kernel_tree(*args, False, 1)
    for parallel in (False, True):
        other = kernel_tree(*args, parallel, chunks)
        for a, b in zip(one, other):
            np.testing.assert_array_equal(a, b)


def ring(n_nodes):
    return Graph.from_edges(n_nodes, [[i, (i + 1) % n_nodes] for i in range(n_nodes)], np.ones(n_nodes))


@pytest.mark.parametrize("parallel, chunks", [(False, 1), (True, 3)])
def test_paths_longer_than_the_level_buffers(parallel, chunks):
    # root 0-1-2; closing node 1 leaves the 39-node way round the ring, longer
    # than the buffers sized from the root, so those grow and the search is redone
    g = ring(40)
    out = kernel_tree(g, 0, 2, 1, 1, 0, True, True, True, 0, np.ones(g.n_edges, bool), parallel, chunks)
    depth, parent, centre, status, cost, ptr, nodes, pedges, optr, oedges, pops = out
    assert status.tolist() == [0, 0] and centre.tolist() == [-1, 1]
    assert nodes[ptr[1]:ptr[2]].tolist() == [0] + list(range(39, 1, -1))
    assert cost.tolist() == [2.0, 38.0]
    recs, ref_pops = ref_tree(g, 0, 2, 1, 1, 0, True, True, True, 0, np.ones(g.n_edges, bool))
    assert pops + 40 == ref_pops  # the reference counts the distance field's 40 pops too


def test_heap_grows_past_its_first_size():
    # a star: popping the centre pushes 5000 leaves, more than the heap's first 4096 entries
    k = 5000
    g = Graph.from_edges(k + 1, [[0, i] for i in range(1, k + 1)], np.arange(1, k + 1) / k)
    want = dijkstra(sp.csr_array((g.cost, g.indices, g.indptr), shape=(k + 1, k + 1)), indices=1)
    np.testing.assert_array_equal(shortest_distances(g, 1), want)
    path, c = shortest_path(g, 1, k)
    assert path.tolist() == [1, 0, k] and c == want[k]


def test_a_kept_distance_field_gives_the_same_tree():
    g = random_grid(5, 6, 7, 4)
    mask = np.random.default_rng(5).random(g.n_edges) < 0.9
    goal = g.n_nodes - 1
    fresh = [short_diverse_paths(g, 0, goal, rng=np.random.default_rng(1), open_mask=mask)]
    other = mask.copy()
    other[np.flatnonzero(mask)[:3]] = False
    short_diverse_paths(g, 0, goal, rng=np.random.default_rng(1), open_mask=other)  # another field in between
    for _ in range(2):  # the first recomputes the field, the second reuses it
        fresh.append(short_diverse_paths(g, 0, goal, rng=np.random.default_rng(1), open_mask=mask.copy()))
    reused = mask.copy()
    t = short_diverse_paths(g, 0, goal, rng=np.random.default_rng(1), open_mask=reused)
    reused[:] = False  # the kept field is the graph's, not the caller's array
    again = short_diverse_paths(g, 0, goal, rng=np.random.default_rng(1), open_mask=mask)
    for x in fresh[1:] + [t, again]:
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(x, f), getattr(fresh[0], f), err_msg=f)
    # the field with every edge open is kept apart from the others
    a = short_diverse_paths(g, 0, goal, rng=np.random.default_rng(2))
    short_diverse_paths(g, 0, goal, rng=np.random.default_rng(2), open_mask=mask)
    b = short_diverse_paths(g, 0, goal, rng=np.random.default_rng(2), open_mask=np.ones(g.n_edges, bool))
    c = short_diverse_paths(g, 0, 7, rng=np.random.default_rng(2))  # another goal: a new field
    seed = int(np.random.default_rng(2).integers(0, 2 ** 63, dtype=np.int64))
    want = as_arrays(*ref_tree(g, 0, 7, 4, 4, 1, False, True, True, seed, np.ones(g.n_edges, bool)))
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        np.testing.assert_array_equal(getattr(c, f), want[f], err_msg=f)
