"""A tour's exports: waypoints as points and ``wpt``, one line / ``trkseg`` per leg, files that parse back."""

import json
import xml.etree.ElementTree as ET

import gpxpy
import numpy as np
import pytest

from terrainnav import export
from terrainnav.graph import grid_graph
from terrainnav.kml import KML_NS, kml_text
from terrainnav.legs import route_legs, stop_names, waypoint_steps
from terrainnav.terrain import Terrain

UTM = (30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0)  # UTM 17N, 30 m cells
GPX = "{" + export.GPX_NS + "}"
KML = "{" + KML_NS + "}"


@pytest.fixture
def tg():
    r, c = np.mgrid[0:6, 0:7]
    t = Terrain.from_array(250.0 + 10.0 * r + 3.0 * c, height_range=(0, 10), transform=UTM, crs="EPSG:32617")
    return t, grid_graph(t, 4)


def nodes(g, cells):
    node = g.node_of_cell()
    return np.array([node[r, c] for r, c in cells], dtype=np.int64)


#: Start (0,0) -> W1 (0,3) -> W2 (3,3) -> back over (2,3) to W3 (2,5) -> Goal (5,5); W2's cell is passed
#: on no other leg, and (0,3) again only after W1.
CELLS = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3), (2, 3), (2, 4), (2, 5), (3, 5), (4, 5), (5, 5)]
WAYPOINT_CELLS = [(0, 3), (3, 3), (2, 5)]


# -- legs -----------------------------------------------------------------------------
def test_legs_cover_the_route_and_share_their_waypoints():
    route = np.array([5, 6, 7, 8, 7, 9, 10])
    wps = [8, 9]
    steps = waypoint_steps(route, wps)
    assert steps == (3, 5)
    legs = route_legs(route, wps, 10)
    assert [(leg.origin, leg.target, leg.complete) for leg in legs] == [
        ("Start", "W1", True), ("W1", "W2", True), ("W2", "Goal", True)]
    assert np.concatenate([legs[0].nodes(route)] + [leg.nodes(route)[1:] for leg in legs[1:]]).tolist() == \
        route.tolist()
    for a, b in zip(legs, legs[1:]):
        assert a.last_step == b.first_step
    assert stop_names(len(wps)) == ("Start", "W1", "W2", "Goal")


def test_a_waypoint_passed_too_early_does_not_count():
    # 9 (W2) is passed before 8 (W1); it counts only on the way back
    assert waypoint_steps([5, 9, 8, 9, 10], [8, 9]) == (2, 3)


def test_a_mission_that_ends_early_has_an_open_last_leg():
    legs = route_legs([0, 1, 2, 3], [2, 7], 9)
    assert [(leg.target, leg.first_step, leg.last_step, leg.complete) for leg in legs] == [
        ("W1", 0, 2, True), ("W2", 2, 3, False)]


def test_given_steps_must_be_where_the_route_is_on_the_waypoint():
    with pytest.raises(ValueError, match="waypoint step 1"):
        route_legs([0, 1, 2, 3], [2], 3, steps=[1])


# -- GeoJSON ---------------------------------------------------------------------------
def test_geojson_has_waypoint_points_and_one_line_per_leg(tg):
    t, g = tg
    route, wps = nodes(g, CELLS), nodes(g, WAYPOINT_CELLS).tolist()
    doc = export.geojson_route(t, g, route, start=route[0], goal=route[-1], waypoints=wps,
                               leg_properties=[{"plan_cost": 1.5}])
    doc = json.loads(export.geojson_text(doc))  # what the file holds
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds == ["route", "start", "waypoint", "waypoint", "waypoint", "goal", "leg", "leg", "leg", "leg"]
    line = doc["features"][0]
    assert (line["properties"]["waypoints"], line["properties"]["legs"]) == (3, 4)
    pos = line["geometry"]["coordinates"]
    points = [f for f in doc["features"] if f["properties"]["kind"] == "waypoint"]
    assert [(p["properties"]["name"], p["properties"]["order"], p["properties"]["step"]) for p in points] == [
        ("W1", 1, 3), ("W2", 2, 6), ("W3", 3, 9)]
    for p in points:  # a waypoint sits on the route where the tour reaches it
        assert p["geometry"]["coordinates"] == pos[p["properties"]["step"]]
    legs = [f for f in doc["features"] if f["properties"]["kind"] == "leg"]
    joined = legs[0]["geometry"]["coordinates"] + [q for f in legs[1:] for q in f["geometry"]["coordinates"][1:]]
    assert joined == pos
    lp = [f["properties"] for f in legs]
    assert [(p["leg"], p["from"], p["to"], p["complete"]) for p in lp] == [
        (1, "Start", "W1", True), (2, "W1", "W2", True), (3, "W2", "W3", True), (4, "W3", "Goal", True)]
    assert lp[0]["plan_cost"] == 1.5 and "plan_cost" not in lp[1]
    assert sum(p["cost"] for p in lp) == pytest.approx(g.path_cost(route))
    assert sum(p["steps"] for p in lp) == len(route) - 1


def test_without_waypoints_the_document_is_unchanged(tg):
    t, g = tg
    route = nodes(g, CELLS)
    plain = export.geojson_route(t, g, route, start=route[0], goal=route[-1], vantage=[int(route[2])])
    assert [f["properties"]["kind"] for f in plain["features"]] == ["route", "start", "goal", "vantage"]
    assert "waypoints" not in plain["features"][0]["properties"]


def test_an_unfinished_tour_marks_what_was_not_reached(tg):
    t, g = tg
    route, wps = nodes(g, CELLS[:8]), nodes(g, WAYPOINT_CELLS).tolist()  # ends between W2 and W3
    doc = export.geojson_route(t, g, route, start=route[0], goal=int(nodes(g, [(5, 5)])[0]), waypoints=wps,
                               waypoint_steps=[3, 6])
    props = {f["properties"].get("name", f["properties"]["kind"]): f["properties"] for f in doc["features"]}
    assert (props["W1"]["step"], props["W2"]["step"], props["W3"]["step"], props["goal"]["step"]) == (3, 6, None, None)
    legs = [f["properties"] for f in doc["features"] if f["properties"]["kind"] == "leg"]
    assert [(p["to"], p["complete"], p["last_step"]) for p in legs] == [("W1", True, 3), ("W2", True, 6),
                                                                       ("W3", False, 7)]


# -- GPX -------------------------------------------------------------------------------
def test_gpx_has_waypoints_and_one_segment_per_leg(tg, tmp_path):
    t, g = tg
    route, wps = nodes(g, CELLS), nodes(g, WAYPOINT_CELLS).tolist()
    out = tmp_path / "tour.gpx"
    export.write_gpx(out, t, g, route, start=route[0], goal=route[-1], vantage=[int(route[1])], waypoints=wps)
    with open(out) as fh:
        doc = gpxpy.parse(fh)
    assert [w.name for w in doc.waypoints] == ["Start", "W1", "W2", "W3", "Goal", "V1"]
    assert [w.type for w in doc.waypoints] == ["start", "waypoint", "waypoint", "waypoint", "goal", "vantage"]
    assert "reached at step 6" in doc.waypoints[2].description
    (trk,) = doc.tracks
    segs = trk.segments
    assert [len(s.points) for s in segs] == [4, 4, 4, 4]
    by_name = {w.name: w for w in doc.waypoints}
    for k, (a, b) in enumerate(zip(segs, segs[1:])):
        # consecutive segments meet at the waypoint's own position
        w = by_name[f"W{k + 1}"]
        assert (a.points[-1].latitude, a.points[-1].longitude) == (b.points[0].latitude, b.points[0].longitude)
        assert (w.latitude, w.longitude) == (b.points[0].latitude, b.points[0].longitude)
    flat = [segs[0].points[0]] + [p for s in segs for p in s.points[1:]]
    assert len(flat) == len(route)
    geo = export.geojson_route(t, g, route, start=route[0], goal=route[-1], waypoints=wps)
    assert [[p.longitude, p.latitude, p.elevation] for p in flat] == geo["features"][0]["geometry"]["coordinates"]


def test_gpx_follows_the_gpx_1_1_element_order(tg):
    t, g = tg
    route, wps = nodes(g, CELLS), nodes(g, WAYPOINT_CELLS).tolist()
    root = ET.fromstring(export.gpx_route(t, g, route, start=route[0], goal=route[-1], waypoints=wps))
    assert root.tag == GPX + "gpx" and root.get("version") == "1.1"
    assert [c.tag[len(GPX):] for c in root] == ["metadata"] + ["wpt"] * 5 + ["trk"]
    for wpt in root.findall(GPX + "wpt"):  # wptType: ele, ..., name, cmt, desc, src, link, sym, type
        assert float(wpt.get("lat")) and float(wpt.get("lon"))
        assert [c.tag[len(GPX):] for c in wpt] == ["ele", "name", "desc", "sym", "type"]
    trk = root.find(GPX + "trk")  # trkType: name, cmt, desc, src, link, number, type, extensions, trkseg*
    tags = [c.tag[len(GPX):] for c in trk]
    assert tags == ["name", "desc", "type"] + ["trkseg"] * 4
    for seg in trk.findall(GPX + "trkseg"):
        assert {c.tag for c in seg} == {GPX + "trkpt"}


# -- KML -------------------------------------------------------------------------------
def test_kml_has_a_legs_folder_and_the_waypoints(tg):
    t, g = tg
    route, wps = nodes(g, CELLS), nodes(g, WAYPOINT_CELLS).tolist()
    doc = export.geojson_route(t, g, route, start=route[0], goal=route[-1], waypoints=wps, waypoint_steps=[3, 6, 9])
    root = ET.fromstring(kml_text(doc).split("?>", 1)[1])
    folders = {f.find(KML + "name").text: f for f in root.iter(KML + "Folder")}
    assert set(folders) == {"Route", "Legs", "Waypoints"}
    legs = folders["Legs"].findall(KML + "Placemark")
    assert [p.find(KML + "name").text for p in legs] == ["leg 1: Start to W1", "leg 2: W1 to W2", "leg 3: W2 to W3",
                                                        "leg 4: W3 to Goal"]
    assert [p.find(KML + "styleUrl").text for p in legs] == ["#leg1", "#leg2", "#leg1", "#leg2"]
    styles = {s.get("id") for s in root.iter(KML + "Style")}
    assert {"leg1", "leg2", "waypoint"} <= styles
    names = [p.find(KML + "name").text for p in folders["Waypoints"].findall(KML + "Placemark")]
    assert names == ["Start", "W1", "W2", "W3", "Goal"]
    n_coords = [len(p.find(f"{KML}LineString/{KML}coordinates").text.split()) for p in legs]
    assert n_coords == [4, 4, 4, 4]


def test_kml_leg_descriptions_give_length_and_cost_with_units(tg):
    t, g = tg
    route, wps = nodes(g, CELLS), nodes(g, WAYPOINT_CELLS).tolist()
    doc = export.geojson_route(t, g, route, start=route[0], goal=route[-1], waypoints=wps,
                               properties={"cost_model": "tobler"})
    root = ET.fromstring(kml_text(doc).split("?>", 1)[1])
    legs = [f for f in root.iter(KML + "Folder") if f.find(KML + "name").text == "Legs"][0]
    first = legs.find(KML + "Placemark").find(KML + "description").text
    assert first.startswith("steps 0 to 3, 3 m, cost ") and first.endswith(" s")  # 1 m cells
