"""Obstacles: GeoJSON polygons in lon/lat, map x,y and row,col; ovals along the path; the default radii."""

import numpy as np
import pytest

from terrainnav.errors import InvalidScenarioError
from terrainnav.obstacles import default_oval_radii, oval_edges, path_ovals, polygon_obstacles
from terrainnav.georef import to_lonlat
from terrainnav.graph import grid_graph
from terrainnav.terrain import Terrain

# A 6 x 8 UTM zone 16N grid of 30 m cells (Jacksboro is in zone 16/17).
TRANSFORM = (30.0, 0.0, 750000.0, 0.0, -30.0, 4040000.0)


@pytest.fixture
def utm():
    z = np.arange(48.0).reshape(6, 8)
    t = Terrain.from_array(z, cell_size=(30.0, 30.0), height_range=(0, 10), transform=TRANSFORM, crs="EPSG:32616")
    return t, grid_graph(t, 4)


def box_rc(r0, r1, c0, c1):
    """Corners (in cell-corner units) of the box around rows r0..r1, cols c0..c1."""
    return [(r0, c0), (r0, c1 + 1), (r1 + 1, c1 + 1), (r1 + 1, c0), (r0, c0)]


def expected_edges(g, cells):
    inside = np.array([(int(r), int(c)) in cells for r, c in g.node_rc])
    return np.flatnonzero(inside[g.edges[:, 0]] & inside[g.edges[:, 1]])


def ring_in(t, corners, mode):
    a, b, c, d, e, f = t.transform
    xs = [a * q + b * r + c for r, q in corners]
    ys = [d * q + e * r + f for r, q in corners]
    if mode == "xy":
        return [[x, y] for x, y in zip(xs, ys)]
    lon, lat = to_lonlat(t.crs, np.array(xs), np.array(ys))
    return [[float(u), float(v)] for u, v in zip(lon, lat)]


@pytest.mark.parametrize("mode", ["lonlat", "xy"])
def test_polygon_removes_exactly_the_edges_inside(utm, mode):
    t, g = utm
    cells = {(r, c) for r in range(1, 4) for c in range(2, 6)}
    gj = {"type": "FeatureCollection", "coords": mode, "features": [
        {"type": "Feature", "properties": {"p": 0.3},
         "geometry": {"type": "Polygon", "coordinates": [ring_in(t, box_rc(1, 3, 2, 5), mode)]}}]}
    (obs,) = polygon_obstacles(t, g, gj, 0.5)
    np.testing.assert_array_equal(obs.edges, expected_edges(g, cells))
    assert len(obs.edges) == 3 * 3 + 2 * 4  # 3 rows x 3 horizontal + 2 x 4 vertical


def _in_crs(ring_xy, crs):
    from terrainnav.georef import reproject

    x, y = reproject("EPSG:32616", crs, [p[0] for p in ring_xy], [p[1] for p in ring_xy])
    return [[float(a), float(b)] for a, b in zip(x, y)]


@pytest.mark.parametrize("name, ring", [
    # what QGIS / ogr2ogr write for a layer saved in the map's CRS, or in another one
    ("urn:ogc:def:crs:EPSG::32616", lambda xy: xy),
    ("urn:ogc:def:crs:OGC:1.3:CRS84", lambda xy: _in_crs(xy, "OGC:CRS84")),
    ("EPSG:32617", lambda xy: _in_crs(xy, "EPSG:32617")),
])
def test_a_crs_member_puts_the_positions_in_that_crs(utm, name, ring):
    t, g = utm
    cells = {(r, c) for r in range(1, 4) for c in range(2, 6)}
    geom = {"type": "Polygon", "coordinates": [ring(ring_in(t, box_rc(1, 3, 2, 5), "xy"))]}
    gj = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": name}},
          "features": [{"type": "Feature", "geometry": geom}]}
    (obs,) = polygon_obstacles(t, g, gj, 0.5)
    np.testing.assert_array_equal(obs.edges, expected_edges(g, cells))


@pytest.mark.parametrize("top, match", [
    ({"coords": "xy", "crs": {"type": "name", "properties": {"name": "EPSG:32616"}}}, "'coords' or 'crs', not both"),
    ({"crs": {"type": "link", "properties": {"href": "x.prj"}}}, "'crs' must be"),
    ({"crs": {"type": "name", "properties": {"name": "not a crs"}}}, "'crs' 'not a crs'"),
    ({}, "positions in the map's CRS need"),  # map metres read as lon/lat: the hint names both ways out
])
def test_a_bad_crs_member_is_named(utm, top, match):
    t, g = utm
    gj = {"type": "FeatureCollection", **top, "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring_in(t, box_rc(1, 3, 2, 5), "xy")]}}]}
    with pytest.raises(InvalidScenarioError, match=match) as e:
        polygon_obstacles(t, g, gj, 0.5, "obs.geojson")
    assert str(e.value).startswith("obs.geojson: ") and "\n" not in str(e.value)


def test_a_crs_member_needs_a_georeferenced_map():
    t = Terrain.from_array(np.zeros((6, 8)), cell_size=(30.0, 30.0))
    gj = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": "EPSG:32616"}},
          "features": [{"type": "Feature", "geometry": {"type": "Polygon",
                                                        "coordinates": [[[1, 1], [1, 3], [3, 3], [1, 1]]]}}]}
    with pytest.raises(InvalidScenarioError, match="no georeferencing"):
        polygon_obstacles(t, grid_graph(t, 4), gj, 0.5, "obs.geojson")


def test_hole_keeps_its_edges(utm):
    t, g = utm
    outer = ring_in(t, box_rc(0, 4, 0, 6), "lonlat")
    hole = ring_in(t, box_rc(2, 2, 3, 3), "lonlat")  # the single cell (2, 3)
    gj = {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [outer, hole]}}
    (obs,) = polygon_obstacles(t, g, gj, 0.5)
    cells = {(r, c) for r in range(0, 5) for c in range(0, 7)} - {(2, 3)}
    np.testing.assert_array_equal(obs.edges, expected_edges(g, cells))


def test_polygon_off_the_map_is_a_clear_error(utm):
    t, g = utm
    far = [[-80.0, 30.0], [-79.9, 30.0], [-79.9, 30.1], [-80.0, 30.0]]
    gj = {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [far]}}
    with pytest.raises(InvalidScenarioError, match="feature 0 holds no edge of the map"):
        polygon_obstacles(t, g, gj, 0.5, "obs.geojson")


SQUARE = [[1, 1], [1, 3], [3, 3], [3, 1], [1, 1]]


@pytest.mark.parametrize("doc, match", [
    ({"type": "FeatureCollection"}, "'features' must be a list"),
    ({"type": "FeatureCollection", "features": 5}, "'features' must be a list"),
    ({"type": "FeatureCollection", "features": []}, "holds no features"),
    ({"type": "FeatureCollection", "features": [5]}, "feature 0 is not an object"),
    ({"type": "Feature", "geometry": {"type": "Point", "coordinates": [1, 1]}}, "is a 'Point'"),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": 5}}, "no list of coordinates"),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[1, 1], [2, 2]]]}}, ">= 3 finite"),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[["a", 1], [2, 2], [3, 1]]]}},
     ">= 3 finite"),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [SQUARE]}, "properties": [1, 2]},
     "properties that are not an object"),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [SQUARE]}, "properties": {"p": 2}},
     "p = 2"),
    ({"type": "Feature", "coords": "polar", "geometry": None}, "'coords' must be"),
    ([1, 2], "expected a GeoJSON FeatureCollection"),
])
def test_malformed_documents_are_named(utm, doc, match):
    t, g = utm
    if isinstance(doc, dict):
        doc = {"coords": "rowcol", **doc}
    with pytest.raises(InvalidScenarioError, match=match) as e:
        polygon_obstacles(t, g, doc, 0.5, "obs.geojson")
    assert str(e.value).startswith("obs.geojson: ")


def test_default_radii_scale_with_the_grid():
    assert default_oval_radii((64, 64)) == (5.0, 3.0)
    assert default_oval_radii((32, 128)) == (10.0, 6.0)
    assert default_oval_radii((10, 10)) == (1.0, 1.0)


def test_path_ovals_sit_on_the_shortest_path_across_it(utm):
    from terrainnav.planning.sampling import shortest_path

    t, g = utm
    start, goal = int(g.node_of_cell()[0, 0]), int(g.node_of_cell()[5, 7])
    path, _ = shortest_path(g, start, goal)
    obs = path_ovals(g, start, goal, 2, 0.4, radii=(2, 1))
    assert len(obs) == 2 and all(o.p == 0.4 for o in obs)
    on_path = {tuple(g.node_rc[v]) for v in path}
    for o in obs:
        assert tuple(o.meta["center_rc"]) in on_path and sorted(o.meta["radii"]) == [1.0, 2.0]
        np.testing.assert_array_equal(o.edges, oval_edges(g, o.meta["center_rc"], o.meta["radii"]))
        assert not np.isin(g.edges[o.edges], [start, goal]).any()
    with pytest.raises(InvalidScenarioError, match="covers the start or the goal"):
        path_ovals(g, start, goal, 1, 0.5, radii=(9, 9))


def test_path_ovals_follow_the_tour_through_the_waypoints(utm):
    from terrainnav.tour import join_legs, shortest_tour

    t, g = utm
    node = g.node_of_cell()
    start, goal, via = int(node[0, 0]), int(node[0, 7]), (int(node[5, 4]),)
    legs, _ = shortest_tour(g, [start, *via, goal])
    tour = {tuple(g.node_rc[v]) for v in join_legs(legs)}
    obs = path_ovals(g, start, goal, 2, 0.4, radii=(1, 1), via=via)
    assert len(obs) == 2
    for o in obs:
        assert tuple(o.meta["center_rc"]) in tour
        assert not np.isin(g.edges[o.edges], [start, goal, *via]).any()
    # the tour dips to row 5 for its waypoint: the straight start-goal path never leaves row 0
    assert max(o.meta["center_rc"][0] for o in obs) >= 2
    # one oval: its place halfway along the tour is the waypoint's; it moves along the tour off it
    (o,) = path_ovals(g, start, goal, 1, 0.4, radii=(1, 1), via=via)
    assert tuple(o.meta["center_rc"]) in tour and not np.isin(g.edges[o.edges], [start, goal, *via]).any()
    with pytest.raises(InvalidScenarioError, match="covers the start, the goal or a waypoint"):
        path_ovals(g, start, goal, 1, 0.5, radii=(9, 9), via=via)


def test_path_ovals_name_the_leg_that_cannot_be_walked():
    z = np.zeros((4, 6))
    z[:, 3] = np.nan  # a wall of nodata: columns 4-5 are cut off
    t = Terrain.from_array(z, cell_size=(30.0, 30.0))
    g = grid_graph(t, 4)
    node = g.node_of_cell()
    with pytest.raises(InvalidScenarioError, match=r"waypoint 1 \(node \d+\) is not reachable from node"):
        path_ovals(g, int(node[0, 0]), int(node[3, 0]), 1, 0.5, via=(int(node[0, 5]),))
    with pytest.raises(InvalidScenarioError, match="the goal is not reachable from node"):
        path_ovals(g, int(node[0, 0]), int(node[0, 5]), 1, 0.5)


def test_chebyshev_to_equals_the_pairwise_distance():
    """The distance transform against the nodes x targets minimum, on grids with nodata."""
    from terrainnav.obstacles import chebyshev_to

    rng = np.random.default_rng(7)
    for _ in range(60):
        h, w = (int(x) for x in rng.integers(2, 25, 2))
        z = rng.random((h, w))
        z[rng.random((h, w)) < 0.2] = np.nan
        z[0, 0] = 0.0
        z[0, 1] = 0.0
        g = grid_graph(Terrain.from_array(z), 8)
        rc = g.node_rc
        targets = rng.choice(g.n_nodes, int(rng.integers(1, min(g.n_nodes, 30) + 1)), replace=False)
        want = np.abs(rc[:, None, :] - rc[targets][None, :, :]).max(axis=2).min(axis=1)
        assert np.array_equal(chebyshev_to(g, targets), want)


def test_window_spread_is_the_ptp_filter():
    """terrain_ovals' 5 x 5 spread (maximum - minimum filter) equals generic_filter(np.ptp)."""
    from scipy import ndimage

    x = np.random.default_rng(3).normal(size=(17, 23)).cumsum(axis=1)
    ptp = ndimage.generic_filter(x, np.ptp, size=5, mode="nearest")
    spread = ndimage.maximum_filter(x, size=5, mode="nearest") - ndimage.minimum_filter(x, size=5, mode="nearest")
    assert np.array_equal(ptp, spread)
