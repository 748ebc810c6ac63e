"""Tour previews: waypoints W1, W2... as squares and every leg numbered, on the route the preview shows."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from toys import staircase
from terrainnav import plot
from terrainnav.errors import NodeNotFound
from terrainnav.plot.tour import leg_numbers


def labels(ax):
    return sorted(t.get_text() for t in ax.texts if t.get_gid() == "terrainnav-label")


def tour(scen):
    """The staircase with waypoints at its steps 4, 11 and 18."""
    path = staircase(scen.graph, (0, 0), (11, 13))
    return replace(scen, waypoints=(int(path[4]), int(path[11]), int(path[18]))), path


def test_waypoints_and_leg_numbers_on_the_intended_tour(scen):
    s, path = tour(scen)
    ax = plot.plot_mission(s, plan=path, lam=3, vantage=0)
    assert {"W1", "W2", "W3", "Start", "Goal"} <= set(labels(ax))
    nums = leg_numbers(ax)
    assert [n for n, _, _ in nums] == [1, 2, 3, 4]
    rc = s.graph.node_rc
    # each number sits on its leg's middle node: legs are steps 0-4, 4-11, 11-18, 18-end
    ends = [0, 4, 11, 18, len(path) - 1]
    for (n, x, y), a, b in zip(nums, ends, ends[1:]):
        mid = path[a:b + 1][(b - a + 1) // 2]
        r, c = rc[mid]
        assert (x, y) == pytest.approx(plot.frame.frame_of(s.terrain, s.terrain.shape).xy(r, c))
    assert "3 waypoints, 4 legs" in ax.get_title()
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "waypoint W1–W3, in visiting order" in entries
    assert any(e.startswith("leg number") for e in entries)


def test_a_flown_tour_is_numbered_by_the_mission_steps(scen):
    s, path = tour(scen)
    walked = path[:15]  # ended between W2 and W3
    ms = SimpleNamespace(agent="lambda=3", path=walked, intended=[(0, path)], replans=0, cost=1.0, reached=False,
                         steps=14, vantage_points=[], waypoints=s.waypoints, waypoint_steps=(4, 11), blocked=())
    ax = plot.plot_mission(s, plan=path, mission=ms, lam=3, vantage=0)
    assert [n for n, _, _ in leg_numbers(ax)] == [1, 2, 3]
    assert "3 waypoints, 2 reached" in ax.get_title()


def test_no_waypoints_no_tour_marks(scen):
    ax = plot.plot_mission(scen, plan=staircase(scen.graph, (0, 0), (11, 13)), vantage=0)
    assert leg_numbers(ax) == [] and not any(t.startswith("W") for t in labels(ax))


def test_waypoints_off_the_graph_are_refused(scen):
    with pytest.raises(NodeNotFound, match="waypoints"):
        plot.plot_mission(scen, plan=staircase(scen.graph, (0, 0), (11, 13)), waypoints=[10**6])


def test_field_scale_tour_preview_is_legible(scen, tmp_path):
    """The saved preview keeps the leg numbers inside the map and apart from each other."""
    s, path = tour(scen)
    ax = plot.plot_mission(s, plan=path, lam=3)
    out = tmp_path / "tour.png"
    plot.save_preview(out, ax)
    assert out.stat().st_size > 10_000
    fig = ax.figure
    r = fig.canvas.get_renderer()
    boxes = [t.get_window_extent(r) for t in ax.texts if t.get_gid() == "terrainnav-leg"]
    frame = ax.get_window_extent(r)
    assert all(frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 and b.y1 <= frame.y1 for b in boxes)
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
    assert np.isfinite([b.width for b in boxes]).all()


def test_the_first_plan_of_each_leg_is_not_drawn_as_a_replan(scen):
    s, path = tour(scen)
    ms = SimpleNamespace(agent="lambda=3", path=path, intended=[(0, path), (4, path[4:]), (7, path[7:]),
                                                                (11, path[11:]), (18, path[18:])],
                         replans=4, cost=1.0, reached=True, steps=len(path) - 1, vantage_points=[],
                         waypoints=s.waypoints, waypoint_steps=(4, 11, 18), blocked=())
    ax = plot.plot_mission(s, plan=path, mission=ms, lam=3, vantage=0)
    assert [t for t in labels(ax) if t.startswith("R")] == ["R1"]  # only the replan at step 7
