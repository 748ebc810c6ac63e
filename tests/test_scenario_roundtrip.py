"""Hypothesis round trips of scenario files: `Scenario.save` then `Scenario.load`.

Version 1 (graph and visibility inlined), two kinds of random scenario: grid
scenarios (a small terrain with nodata, its grid graph, georeferencing or not)
and plain graphs (random symmetric arcs with a cost per direction, no terrain).
Each gets random visibility lists (the incident edges included, as the format
adds them on load), random obstacles, waypoints (none equal to its neighbour
among start, waypoints, goal; any other list is refused, by the constructor
and the loader alike) and JSON metadata.  What the
format stores must come back equal: the graph arrays bit for bit, ``vis(v)``
for every node, obstacles with their edges, probabilities and metadata, start,
goal, waypoints, name, metadata, and for grid scenarios the heights,
elevations, cell size, CRS, transform and height range.

Version 2 (a reference to a map file): random small maps, saved, and random
scenarios on them.  The graph, visibility and terrain must come back as the
map file gives them (``load_map``), the rest as built, and the scenario must
still load after its folder has moved.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from terrainnav.errors import InvalidScenarioError
from terrainnav.graph import Graph, grid_graph
from terrainnav.map import Map, load_map, save_map
from terrainnav.scenario import MapRef, Obstacle, Scenario
from terrainnav.terrain import Terrain
from terrainnav.visibility import Visibility, VisibilityModel

SETTINGS = settings(max_examples=80, deadline=None)

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8)
json_dicts = st.dictionaries(st.text(max_size=6), json_values, max_size=3)
costs = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)


@st.composite
def grid_parts(draw):
    h, w = draw(st.integers(1, 5)), draw(st.integers(2, 5))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    z = rng.normal(200.0, 30.0, (h, w))
    z[rng.random((h, w)) < draw(st.sampled_from([0.0, 0.25]))] = np.nan
    kw = {}
    if draw(st.booleans()):
        kw.update(transform=(30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0), crs="EPSG:32617", cell_size=(30.0, 30.0))
    else:
        kw.update(cell_size=(draw(st.floats(0.5, 50.0)), draw(st.floats(0.5, 50.0))))
    ok = np.isfinite(z)
    assume(ok.sum() >= 2 and np.nanmax(z) > np.nanmin(z))
    t = Terrain.from_array(z, height_range=draw(st.sampled_from([None, (0.0, 10.0)])), **kw)
    g = grid_graph(t, draw(st.sampled_from([4, 8])), cost=draw(st.sampled_from(["slope", "slope-printed"])))
    assume(g.n_edges > 0)
    return g, t


@st.composite
def plain_parts(draw):
    n = draw(st.integers(2, 8))
    pairs = [(u, v) for u in range(n) for v in range(u + 1, n)]
    chosen = draw(st.lists(st.sampled_from(pairs), min_size=1, unique=True))
    g = Graph.from_edges(n, chosen, [draw(costs) for _ in chosen], [draw(costs) for _ in chosen])
    return g, None


@st.composite
def scenarios(draw):
    g, t = draw(st.one_of(grid_parts(), plain_parts()))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    lists = [np.flatnonzero(rng.random(g.n_edges) < 0.3) for _ in range(g.n_nodes)]
    vis = Visibility.from_lists(g, lists)
    return Scenario(g, vis, terrain=t, **draw(placed(g)))


@st.composite
def placed(draw, g):
    """What a scenario puts on the graph ``g``: start, goal, obstacles, waypoints, name, metadata."""
    start, goal = draw(st.lists(st.integers(0, g.n_nodes - 1), min_size=2, max_size=2, unique=True))
    obstacles = tuple(
        Obstacle(draw(st.lists(st.integers(0, g.n_edges - 1), max_size=4)),
                 draw(st.sampled_from([0.0, 1.0]) | st.floats(0.0, 1.0)), draw(json_dicts))
        for _ in range(draw(st.integers(0, 3))))
    return dict(start=start, goal=goal, obstacles=obstacles,
                waypoints=tour_of(start, goal, draw(st.lists(st.integers(0, g.n_nodes - 1), max_size=6))),
                name=draw(st.text(max_size=10)), meta=draw(json_dicts))


def tour_of(start, goal, nodes) -> tuple:
    """``nodes`` as waypoints, dropping any that would equal its neighbour in start, waypoints, goal."""
    out = []
    for v in nodes:
        if v != (out[-1] if out else start):
            out.append(v)
    if out and out[-1] == goal:
        out.pop()
    return tuple(out)


def neighbour_clash(start, waypoints, goal) -> bool:
    stops = (start, *waypoints, goal)
    return any(a == b for a, b in zip(stops[:-1], stops[1:]))


def assert_same_scenario(a, b):
    for name in ("indptr", "indices", "cost", "edge_id", "edges"):
        x, y = getattr(a.graph, name), getattr(b.graph, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)
    if a.graph.node_rc is None:
        assert b.graph.node_rc is None and b.graph.grid_shape is None
    else:
        np.testing.assert_array_equal(a.graph.node_rc, b.graph.node_rc)
        assert a.graph.grid_shape == b.graph.grid_shape
    for v in range(a.graph.n_nodes):
        np.testing.assert_array_equal(a.visibility.row(v), b.visibility.row(v), err_msg=f"vis({v})")
    assert (a.start, a.goal, a.waypoints, a.name, a.meta) == (b.start, b.goal, b.waypoints, b.name, b.meta)
    assert a.map_ref == b.map_ref
    assert len(a.obstacles) == len(b.obstacles)
    for o, q in zip(a.obstacles, b.obstacles):
        np.testing.assert_array_equal(o.edges, q.edges)
        assert (o.p, o.meta) == (q.p, q.meta)
    if a.terrain is None:
        assert b.terrain is None
        return
    ta, tb = a.terrain, b.terrain
    np.testing.assert_array_equal(ta.valid, tb.valid)
    for name in ("heights", "elevation"):
        np.testing.assert_array_equal(getattr(ta, name), getattr(tb, name), err_msg=name)
    for name in ("cell_size", "transform", "crs", "height_range"):
        assert getattr(ta, name) == getattr(tb, name), name


@SETTINGS
@given(scenarios())
def test_save_then_load_gives_the_scenario_back(s):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "s.json"
        s.save(p)
        back = Scenario.load(p)
        assert [f.name for f in Path(d).iterdir()] == ["s.json"]
        assert_same_scenario(s, back)
        back.save(Path(d) / "again.json")
        assert (Path(d) / "again.json").read_text() == p.read_text()


@SETTINGS
@given(scenarios())
def test_dict_round_trip(s):
    assert_same_scenario(s, Scenario.from_dict(s.to_dict()))


@SETTINGS
@given(scenarios(), st.data())
def test_waypoints_are_taken_exactly_when_no_stop_equals_its_neighbour(s, data):
    """Any list of node ids: the constructor, ``with_waypoints`` and the loader agree, and
    refuse exactly the lists with a waypoint equal to its neighbour (start and goal included)."""
    n = s.graph.n_nodes
    wps = tuple(data.draw(st.lists(st.integers(0, n - 1) | st.sampled_from([s.start, s.goal]), max_size=6)))
    clash = neighbour_clash(s.start, wps, s.goal)
    d = {**s.to_dict(), "waypoints": list(wps)}
    if clash:
        with pytest.raises(InvalidScenarioError, match="equals its neighbour"):
            s.with_waypoints(wps)
        with pytest.raises(InvalidScenarioError, match=r"^doc: .*equals its neighbour"):
            Scenario.from_dict(d, "doc")
        return
    w = s.with_waypoints(wps)
    assert w.waypoints == wps and w.stops == (s.start, *wps, s.goal) and w.n_legs == len(wps) + 1
    assert s.waypoints == tour_of(s.start, s.goal, s.waypoints)      # the original is untouched
    assert_same_scenario(w, Scenario.from_dict(d))


@st.composite
def map_scenarios(draw, folder):
    """A small grid map saved as ``folder/m.npz`` (matrix stored, model only, or no visibility) and a
    scenario made on that file."""
    g, t = draw(grid_parts())
    kind = draw(st.sampled_from(["stored", "model", "none"]))
    model = VisibilityModel("gate", max_range=draw(st.none() | st.sampled_from([1.0, 3.0])))
    vis = None
    if kind == "stored":
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        vis = Visibility.from_lists(g, [np.flatnonzero(rng.random(g.n_edges) < 0.3) for _ in range(g.n_nodes)])
    path = Path(folder) / "m.npz"
    save_map(Map(t, g, vis, {}, None if kind == "none" else model), path)
    m = load_map(path)
    v = m.visibility if m.visibility is not None else Visibility.incident_only(m.graph)
    return Scenario(m.graph, v, terrain=m.terrain, map_ref=MapRef.of(path), **draw(placed(m.graph)))


@settings(max_examples=30, deadline=None)
@given(st.data())
def test_version_2_round_trip_takes_graph_visibility_and_terrain_from_the_map(data):
    with tempfile.TemporaryDirectory() as d:
        here = Path(d) / "here"
        here.mkdir()
        s = data.draw(map_scenarios(here))
        s.save(here / "s.json")
        back = Scenario.load(here / "s.json")
        assert_same_scenario(s, back)
        ta, tb = s.terrain, back.terrain
        for name in ("source", "meta"):
            assert getattr(ta, name) == getattr(tb, name), name
        # the folder moved as a whole: the map is found beside the scenario again
        shutil.move(here, Path(d) / "there")
        moved = Scenario.load(Path(d) / "there" / "s.json")
        assert moved.map_ref == MapRef.of(Path(d) / "there" / "m.npz")
        assert_same_scenario(back, dataclasses.replace(moved, map_ref=back.map_ref))
