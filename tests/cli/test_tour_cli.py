"""``--via`` and ``--order`` on ``scenario`` and ``plan``: every point form, the order printed and saved,
the report's waypoints and legs, and the tour in every output file."""

from __future__ import annotations

import itertools
import json

import gpxpy
import numpy as np
import pytest

from terrainnav.map import load_map
from terrainnav.scenario import Scenario

from .clitools import assert_ok, run

#: On the 10 x 10 test map (start 0,9, goal 9,0): three waypoints whose best order is not the given one.
VIA = ("9,9", "0,0", "5,8")


def via_args(points=VIA):
    return [a for p in points for a in ("--via", p)]


def node_at(map_file, r, c):
    return int(load_map(map_file).graph.node_of_cell()[r, c])


def test_scenario_saves_the_given_order_and_prints_it(map_file, tmp_path):
    out = tmp_path / "tour.json"
    r = assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--auto-obstacles", 2,
                      "-o", out))
    assert "waypoints in visiting order: W1 (9,9), W2 (0,0), W3 (5,8); order as given" in r.stdout
    s = Scenario.load(out)
    assert s.waypoints == tuple(node_at(map_file, *map(int, p.split(","))) for p in VIA)
    assert s.meta["order"]["method"] == "given" and s.meta["order"]["given"] == list(s.waypoints)
    raw = json.loads(out.read_text())
    assert raw["waypoints"] == list(s.waypoints)


def test_best_order_is_the_least_expected_cost_of_every_order(map_file, tmp_path):
    from terrainnav.planning.order import order_waypoints

    out = tmp_path / "best.json"
    r = assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--auto-obstacles", 2,
                      "--order", "best", "-o", out))
    s = Scenario.load(out)
    given = tuple(node_at(map_file, *map(int, p.split(","))) for p in VIA)
    assert sorted(s.waypoints) == sorted(given)
    # oracle: the expected cost of each of the 3! orders, each computed as a given order
    costs = {perm: order_waypoints(s.with_waypoints(perm), "given").expected_cost
             for perm in itertools.permutations(given)}
    assert costs[s.waypoints] == pytest.approx(min(costs.values()))
    assert s.meta["order"]["expected_cost"] == pytest.approx(min(costs.values()))
    assert s.meta["order"]["given"] == list(given) and s.meta["order"]["exact"] is True
    assert "order best (exact)" in r.stdout
    # plan flies the saved order and keeps the record of how it was chosen
    rep = json.loads(assert_ok(run("plan", out, "--lambda", 0, "--json")).stdout)
    assert [w["node"] for w in rep["waypoints"]] == list(s.waypoints) and rep["order"] == s.meta["order"]


def test_via_takes_every_form_start_takes(map_file, tmp_path):
    from terrainnav.export import node_lonlat

    m = load_map(map_file)
    v = node_at(map_file, 2, 3)
    lon, lat, _ = node_lonlat(m.terrain, m.graph, [v])
    x = m.terrain.transform[2] + 30.0 * 3.5
    y = m.terrain.transform[5] - 30.0 * 2.5
    forms = {"rowcol": ["--via", "2,3"], "node": ["--via", f"node:{v}"], "corner": ["--via", "top-left"],
             "lonlat": ["--lonlat", "--via", f"{lon[0]:.7f},{lat[0]:.7f}"], "xy": ["--xy", "--via", f"{x},{y}"]}
    for name, args in forms.items():
        start, goal = ("0,9", "9,0")
        if name in ("lonlat", "xy"):  # start and goal in the same form
            lo, la, _ = node_lonlat(m.terrain, m.graph, [node_at(map_file, 0, 9), node_at(map_file, 9, 0)])
            start, goal = ((f"{lo[0]:.7f},{la[0]:.7f}", f"{lo[1]:.7f},{la[1]:.7f}") if name == "lonlat" else
                           (f"{500000 + 30 * 9.5},{4000000 - 30 * 0.5}", f"{500000 + 30 * 0.5},{4000000 - 30 * 9.5}"))
        out = tmp_path / f"{name}.json"
        assert_ok(run("scenario", map_file, "--start", start, "--goal", goal, *args, "--auto-obstacles", 1,
                      "-o", out))
        want = node_at(map_file, 0, 0) if name == "corner" else v
        assert Scenario.load(out).waypoints == (want,), name


def test_plan_reports_waypoints_legs_and_the_order(map_file):
    rep = json.loads(assert_ok(run("plan", map_file, "--start", "0,9", "--goal", "9,0", *via_args(),
                                   "--order", "best", "--lambda", 0, "--json")).stdout)
    names = [w["name"] for w in rep["waypoints"]]
    assert names == ["W1", "W2", "W3"] and rep["order"]["method"] == "best"
    route = [d["node"] for d in rep["route"]]
    for w in rep["waypoints"]:  # the intended tour is on each waypoint at its planned step
        assert route[w["planned_step"]] == w["node"] and w["reached"] is None
    steps = [w["planned_step"] for w in rep["waypoints"]]
    assert steps == sorted(steps)
    legs = rep["legs"]
    assert [(l["from"], l["to"]) for l in legs] == [("Start", "W1"), ("W1", "W2"), ("W2", "W3"), ("W3", "Goal")]
    assert sum(l["plan_cost"] for l in legs) == pytest.approx(rep["plan_cost"])
    # lambda = 0 plans the shortest tour: each leg its shortest path
    for leg in legs:
        assert leg["plan_cost"] == pytest.approx(leg["shortest_cost"])
    assert rep["shortest_cost"] == pytest.approx(sum(l["shortest_cost"] for l in legs))
    # the gains of each leg's view, priced by the utility that leg was planned with
    gains = rep["vantage_points"]
    assert gains and all(0 <= d["leg"] < len(legs) and route[d["step"]] == d["node"] for d in gains)
    assert [d["gain"] for d in gains] == sorted((d["gain"] for d in gains), reverse=True)


def test_plan_flies_the_tour_and_says_where_each_waypoint_was_reached(map_file, tmp_path):
    gpx, geo = tmp_path / "t.gpx", tmp_path / "t.geojson"
    r = assert_ok(run("plan", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--lambda", 1,
                      "--auto-obstacles", 2, "--truth-seed", 4, "--n", 2, "--r", 2, "--gpx", gpx, "--geojson", geo,
                      "--preview", tmp_path / "t.png"))
    assert "tour: Start (0,9) -> W1 (9,9) -> W2 (0,0) -> W3 (5,8) -> Goal (9,0); order as given" in r.stdout
    assert "legs (walked): 1 Start->W1" in r.stdout
    rep = json.loads(assert_ok(run("plan", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--lambda", 1,
                                   "--auto-obstacles", 2, "--truth-seed", 4, "--n", 2, "--r", 2, "--json")).stdout)
    walked = rep["walked"]
    assert rep["mission"]["reached"]
    for w in rep["waypoints"]:
        assert w["reached"] and walked[w["step"]] == w["node"]
    legs = rep["legs"]
    assert sum(l["cost"] for l in legs) == pytest.approx(rep["mission"]["cost"])
    assert [l["last_step"] for l in legs[:-1]] == [w["step"] for w in rep["waypoints"]]
    assert legs[-1]["last_step"] == len(walked) - 1 and all(l["complete"] for l in legs)
    with open(gpx) as fh:
        doc = gpxpy.parse(fh)
    (trk,) = doc.tracks
    assert len(trk.segments) == 4
    assert [w.name for w in doc.waypoints][:5] == ["Start", "W1", "W2", "W3", "Goal"]
    assert sum(len(s.points) for s in trk.segments) - 3 == len(walked)
    feats = json.loads(geo.read_text())["features"]
    assert [f["properties"]["step"] for f in feats if f["properties"]["kind"] == "waypoint"] == \
        [w["step"] for w in rep["waypoints"]]
    assert sum(f["properties"]["kind"] == "leg" for f in feats) == 4


def test_a_scenarios_waypoints_are_flown_and_via_replaces_them(map_file, tmp_path):
    out = tmp_path / "tour.json"
    assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--auto-obstacles", 2,
                  "-o", out))
    rep = json.loads(assert_ok(run("plan", out, "--lambda", 0, "--json")).stdout)
    assert [(w["row"], w["col"]) for w in rep["waypoints"]] == [(9, 9), (0, 0), (5, 8)]
    rep = json.loads(assert_ok(run("plan", out, "--via", "2,2", "--lambda", 0, "--json")).stdout)
    assert [(w["row"], w["col"]) for w in rep["waypoints"]] == [(2, 2)]
    rep = json.loads(assert_ok(run("plan", out, "--order", "best", "--lambda", 0, "--json")).stdout)
    assert rep["order"]["method"] == "best" and rep["order"]["given"] == [w for w in Scenario.load(out).waypoints]
    assert rep["shortest_cost"] <= json.loads(assert_ok(run("plan", out, "--lambda", 0, "--json")).stdout)[
        "shortest_cost"] + 1e-9


def test_many_waypoints_take_the_heuristic(map_file, tmp_path):
    cells = [(r, c) for r in range(1, 9) for c in (1, 7)][:13]
    out = tmp_path / "many.json"
    r = assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0",
                      *via_args([f"{a},{b}" for a, b in cells]), "--auto-obstacles", 1, "--order", "best-2opt",
                      "-o", out))
    s = Scenario.load(out)
    assert len(s.waypoints) == 13 and s.meta["order"]["method"] == "best-2opt"
    assert "order best by 2-opt" in r.stdout
    assert sorted(s.waypoints) == sorted(node_at(map_file, a, b) for a, b in cells)
    assert np.all(np.diff([s.start, *s.waypoints, s.goal]) != 0)


def test_a_waypoint_cut_off_is_reported_not_walked_forever():
    from terrainnav.graph import Graph
    from terrainnav.route import format_route, plan_route
    from terrainnav.scenario import Obstacle
    from terrainnav.visibility import Visibility

    g = Graph.from_edges(4, [[0, 1], [1, 2], [2, 3]], [1.0, 1.0, 1.0])  # a line; edge 1 (1-2) may be blocked
    s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([1], 0.9),), waypoints=(2,))
    res = plan_route(s, lam=0, truth_seed=0)  # seed 0 blocks it
    rep = res.report
    assert rep["mission"]["blocked_obstacles"] == [0] and rep["status"] == "waypoint-cut-off"
    assert rep["waypoints"] == [{"name": "W1", "node": 2, "planned_step": 2, "step": None, "reached": False}]
    assert [(l["to"], l["complete"], l["cost"]) for l in rep["legs"]] == [("W1", False, 1.0), ("Goal", False, None)]
    text = format_route(rep)
    assert "1 Start->W1 1.0000, planned 2.0000, shortest 2.0000, W1 not reached; 2 W1->Goal not started" in text


def test_whole_tour_utility_is_an_option(map_file):
    args = ["plan", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--lambda", 3, "--auto-obstacles", 2,
            "--truth-seed", 4, "--n", 2, "--r", 2, "--json"]
    leg = json.loads(assert_ok(run(*args)).stdout)
    tour = json.loads(assert_ok(run(*args, "--utility", "tour")).stdout)
    for rep in (leg, tour):
        assert rep["mission"]["reached"] and len(rep["legs"]) == 4
        assert rep["mission"]["cost"] >= rep["mission"]["true_shortest_cost"] - 1e-9



@pytest.mark.parametrize("order", ["given", "best"])
def test_auto_obstacles_lie_along_the_tour_and_off_its_stops(map_file, tmp_path, order):
    """The ovals sit on the unblocked shortest tour in the order --order picks with nothing blocked."""
    from terrainnav.sources import order_tour
    from terrainnav.tour import join_legs, shortest_tour

    out = tmp_path / "t.json"
    assert_ok(run("scenario", map_file, "--start", "0,9", "--goal", "9,0", *via_args(), "--order", order,
                  "--auto-obstacles", 2, "--radii", "1,1", "-o", out))
    s = Scenario.load(out)
    bare = Scenario(s.graph, s.visibility, s.start, s.goal, (), s.terrain,
                    waypoints=tuple(node_at(map_file, *map(int, p.split(","))) for p in VIA))
    along = bare if order == "given" else order_tour(bare, order)
    legs, _ = shortest_tour(s.graph, along.stops)
    tour = {tuple(s.graph.node_rc[v]) for v in join_legs(legs)}
    assert s.n_obstacles == 2
    for o in s.obstacles:
        assert tuple(o.meta["center_rc"]) in tour
        assert not np.isin(s.graph.edges[o.edges], s.stops).any()
