"""Mission previews: terrain, route(s), vantage points, obstacles and a caption.

Every category drawn has its own colour (Okabe-Ito) and its own marker or line
style, so the figure still reads in grey print.  See ``docs/previews.md`` for
how to read a preview.
"""

from __future__ import annotations

import math

import numpy as np

from ..costs import cost_unit
from ..errors import InvalidParameterError, NodeNotFound
from ..route_stats import format_duration, format_length, route_figures, scenario_cost_model
from ..vantage import route_vantage_points
from .decorations import corner_load, group_replans, north_arrow, outside_legend, place_labels, scale_bar
from .frame import OKABE_ITO, VANTAGE_COLOURS, cell_overlay, cells_outline, dress, edge_cells, frame_of, new_ax
from .terrain import plot_terrain
from .tour import draw_tour, tour_caption


def _unpack(obj):
    """(terrain, graph, visibility, start, goal, obstacles, name) of a Scenario or Map (waypoints: see plot_mission)."""
    if hasattr(obj, "start") and hasattr(obj, "graph"):  # Scenario
        return (obj.terrain, obj.graph, obj.visibility, obj.start, obj.goal, tuple(obj.obstacles),
                getattr(obj, "name", ""))
    if hasattr(obj, "terrain") and hasattr(obj, "graph"):  # Map
        return obj.terrain, obj.graph, obj.visibility, None, None, (), str(obj.meta.get("name", ""))
    raise TypeError(f"expected a Scenario or a Map, got {type(obj).__name__}")


def _path_of(x):
    if x is None:
        return None
    p = getattr(x, "path", x)
    return None if p is None else np.asarray(p, dtype=np.int64).ravel()


def _fmt(x, spec=".1f"):
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def mission_caption(*, cost=None, obs_reward=None, lam=None, replans=None, reached=None, steps=None, unit=None):
    """One-line summary printed under a preview's title (``unit="s"``: a cost in seconds).

    >>> mission_caption(cost=12.5, obs_reward=3.25, lam=3, replans=1, reached=True, steps=9)
    'route cost 12.5 · observation reward 3.25 · λ = 3 · 1 replan · 9 steps, goal reached'
    >>> mission_caption(cost=43943.4, lam=300, unit="s")
    'route cost 43943 s · observation reward n/a · λ = 300 s'
    """
    timed = unit == "s"
    parts = [f"route cost {_fmt(cost, '.0f') + ' s' if timed and cost is not None else _fmt(cost)}",
             f"observation reward {_fmt(obs_reward, '.3g')}",
             f"λ = {_fmt(lam, 'g')}" + (" s" if timed and lam is not None else "")]
    if replans is not None:
        parts.append(f"{replans} replan" + ("" if replans == 1 else "s"))
    if steps is not None or reached is not None:
        walk = f"{steps} steps" if steps is not None else ""
        if reached is not None:
            walk += (", " if walk else "") + ("goal reached" if reached else "goal NOT reached")
        parts.append(walk)
    return " · ".join(parts)


def plot_mission(scenario_or_map, *, plan=None, mission=None, lam=None, ax=None, start=None, goal=None,
                 obstacles=None, blocked=None, vantage=3, title=None, legend="right", elevation_legend=None,
                 waypoints=None, waypoint_steps=None):
    """A mission preview: terrain, route(s), vantage points, obstacles and a caption.

    Parameters
    ----------
    scenario_or_map : Scenario or Map
        Needs a grid graph (``graph.node_rc``); the terrain (hillshade, georeferencing)
        is used when present.
    plan : Plan or sequence of int, optional
        The intended route (drawn dashed).  With a ``mission`` the first intended
        route of the mission is used when ``plan`` is None.
    mission : Mission, optional
        A flown mission: its walked route is drawn solid and each replan point marked (on a tour,
        not the plans made on reaching a waypoint: the waypoint marks those).
    lam : float, optional
        The agent's λ, for the caption ("n/a" when not given).
    ax : matplotlib Axes, optional
    start, goal : int, optional
        Node ids; default the scenario's (required for a Map).
    obstacles : sequence of Obstacle, optional
        Default the scenario's.  Candidates are outlined (dashed).
    blocked : iterable of int, optional
        Indices of obstacles that are blocked (filled, hatched).
    vantage : int
        How many vantage points of the route to mark, each with the cells it
        reveals first shaded in its colour (0 for none).
    title : str, optional
        First title line (default: the scenario's name or "Mission preview").
    legend : {"right", "below", None}
        Where the legend goes (outside the map), or no legend.
    elevation_legend : bool, optional
        An elevation colour bar stating the contour interval (under the map
        when the legend is on the right, else beside it); default: with a
        legend and a terrain.
    waypoints : sequence of int, optional
        A tour's waypoints in visiting order (default: the mission's, else
        the scenario's); drawn as squares ``W1``, ``W2``..., with each leg of
        the route numbered (:mod:`terrainnav.plot.tour`).
    waypoint_steps : sequence of int, optional
        Steps of the route at which each waypoint was reached (default: the
        mission's, else found on the route).

    The title's lines: ``title``, the caption (cost with its unit, reward,
    λ, replans, outcome) and, on a terrain, the route's figures
    (:mod:`terrainnav.route_stats`: length, climb, steepest step, Tobler time).

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.patheffects as pe
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Polygon

    terrain, graph, vis, s0, g0, obs0, name = _unpack(scenario_or_map)
    if graph.node_rc is None:
        raise InvalidParameterError("plot_mission needs a grid graph (graph.node_rc is None)")
    start = s0 if start is None else int(start)
    goal = g0 if goal is None else int(goal)
    obstacles = obs0 if obstacles is None else tuple(obstacles)
    if blocked is None and mission is not None:
        blocked = getattr(mission, "blocked", None)
    blocked = set() if blocked is None else {int(i) for i in blocked}
    for i in blocked:
        if not 0 <= i < len(obstacles):
            raise InvalidParameterError(f"blocked names obstacle {i}; there are {len(obstacles)}")
    walked = _path_of(getattr(mission, "path", None)) if mission is not None else None
    intended_list = list(getattr(mission, "intended", None) or []) if mission is not None else []
    intended = _path_of(plan)
    if intended is None and intended_list:
        intended = _path_of(intended_list[0][1])
    for label, path in (("plan", intended), ("mission path", walked)):
        if path is not None and len(path) and (path.min() < 0 or path.max() >= graph.n_nodes):
            raise NodeNotFound(f"{label} names a node outside 0..{graph.n_nodes - 1}")
    if start is None and intended is not None and len(intended):
        start = int(intended[0])
    if goal is None and intended is not None and len(intended):
        goal = int(intended[-1])

    if waypoints is None:
        waypoints = getattr(mission, "waypoints", None) if mission is not None else None
        waypoints = getattr(scenario_or_map, "waypoints", ()) if waypoints is None else waypoints
    waypoints = [int(w) for w in waypoints or ()]

    ax = new_ax(ax)
    shape = terrain.shape if terrain is not None else graph.grid_shape
    fr = frame_of(terrain, shape)
    if elevation_legend is None:
        elevation_legend = bool(legend) and terrain is not None
    if terrain is not None:
        plot_terrain(terrain, ax, frame=fr,
                     colorbar=("bottom" if legend == "right" else "right") if elevation_legend else False)
    else:
        dress(ax, fr)
    rc = graph.node_rc

    def xy(nodes):
        nodes = np.asarray(nodes, dtype=np.int64)
        return fr.xy(rc[nodes, 0], rc[nodes, 1])

    handles = []

    # vantage points along the route actually walked (or the intended one)
    route = walked if walked is not None and len(walked) else intended
    cands = list(getattr(mission, "vantage_points", None) or []) if mission is not None else []
    vps = route_vantage_points(graph, vis, route, k=vantage, candidates=cands or None) if (
        vis is not None and route is not None and vantage > 0) else []
    uncertain = np.zeros(graph.n_edges, dtype=bool)
    for o in obstacles:
        uncertain[o.edges] = True
    if vps:
        cols = [VANTAGE_COLOURS[i % len(VANTAGE_COLOURS)] for i in range(len(vps))]
        img = cell_overlay(shape, [edge_cells(graph, e) for _, _, e in vps], cols)
        ax.imshow(img, extent=fr.extent, aspect=fr.aspect, origin="upper", interpolation="nearest", zorder=2)

    # obstacles: hull around the cells their edges join
    for i, o in enumerate(obstacles):
        cells = edge_cells(graph, o.edges)
        if not len(cells):
            continue
        poly = cells_outline(fr, cells)
        if i in blocked:
            ax.add_patch(Polygon(poly, closed=True, facecolor=OKABE_ITO["vermillion"], alpha=0.55, hatch="xxx",
                                 edgecolor=OKABE_ITO["vermillion"], lw=1.6, zorder=3))
        else:
            ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor=OKABE_ITO["vermillion"], lw=1.6,
                                 ls="--", zorder=3))
    if obstacles:
        if len(blocked) < len(obstacles):
            handles.append(Patch(fill=False, edgecolor=OKABE_ITO["vermillion"], ls="--", lw=1.6,
                                 label="possible blockage"))
        if blocked:
            handles.append(Patch(facecolor=OKABE_ITO["vermillion"], alpha=0.55, hatch="xxx",
                                 edgecolor=OKABE_ITO["vermillion"], label="blocked"))

    pts = []  # route points: labels keep clear of them when they can
    marks = []  # markers: labels never cover them
    if walked is not None and len(walked):
        x, y = xy(walked)
        ax.plot(x, y, color="black", lw=2.2, solid_capstyle="round", zorder=5,
                path_effects=[pe.Stroke(linewidth=3.6, foreground="white"), pe.Normal()])
        handles.append(Line2D([], [], color="black", lw=2.2, label="walked route"))
        pts.extend(zip(x, y))
    if intended is not None and len(intended):
        x, y = xy(intended)
        # a white casing under the dashes keeps the route legible over vantage tints and hillshade
        ax.plot(x, y, color="white", lw=8.0, solid_capstyle="round", solid_joinstyle="round", zorder=3.9)
        ax.plot(x, y, color=OKABE_ITO["blue"], lw=5.5, ls=(0, (2.2, 1.2)), zorder=4)
        handles.append(Line2D([], [], color=OKABE_ITO["blue"], lw=5.5, ls=(0, (2.2, 1.2)),
                              path_effects=[pe.Stroke(linewidth=8.0, foreground="white"), pe.Normal()],
                              label="intended tour (before any observation)" if waypoints
                              else "intended route (first plan)"))
        pts.extend(zip(x, y))

    labels = []
    if waypoint_steps is None and walked is not None and len(walked):
        waypoint_steps = getattr(mission, "waypoint_steps", None)
    leg_starts = set(int(k) for k in waypoint_steps or ()) if walked is not None else set()
    replan_nodes = []
    if walked is not None:
        for step, path in intended_list[1:]:
            if int(step) in leg_starts:
                continue  # the first plan of a leg, drawn as its waypoint
            p = _path_of(path)
            node = int(p[0]) if p is not None and len(p) else int(walked[min(int(step), len(walked) - 1)])
            replan_nodes.append(node)
    if replan_nodes:
        x, y = xy(replan_nodes)
        ax.scatter(x, y, marker="D", s=38, facecolor="white", edgecolor="black", lw=1.4, zorder=6.5)
        handles.append(Line2D([], [], marker="D", ls="", ms=8, mfc="white", mec="black", mew=1.6,
                              label="replan point"))
        labels += [(f"R{i + 1}", (a, b), "black") for i, (a, b) in enumerate(zip(x, y))]  # grouped below
    for i, (step, node, edges) in enumerate(vps):
        (x,), (y,) = xy([node])
        c = VANTAGE_COLOURS[i % len(VANTAGE_COLOURS)]
        ax.scatter([x], [y], marker="^", s=150, facecolor=c, edgecolor="black", lw=1.4, zorder=6)
        n_obs = int(uncertain[edges].sum())
        extra = f", {n_obs} uncertain" if n_obs else ""
        handles.append(Patch(facecolor=c, alpha=0.6, edgecolor="black",
                             label=f"V{i + 1} (step {step}): sees {len(edges)} new edges{extra}"))
        labels.append((f"V{i + 1}", (x, y), "black"))
    if waypoints:
        if max(waypoints) >= graph.n_nodes or min(waypoints) < 0:
            raise NodeNotFound(f"waypoints name a node outside 0..{graph.n_nodes - 1}")
        w_labels, w_marks, w_handles = draw_tour(ax, xy, route, waypoints, goal, waypoint_steps)
        labels += w_labels
        marks += w_marks
        handles += w_handles
    for label, node, marker, colour, size in (("Start", start, "o", OKABE_ITO["green"], 150),
                                              ("Goal", goal, "*", OKABE_ITO["orange"], 320)):
        if node is None:
            continue
        (x,), (y,) = xy([node])
        ax.scatter([x], [y], marker=marker, s=size, facecolor=colour, edgecolor="black", lw=1.4, zorder=7)
        handles.append(Line2D([], [], marker=marker, ls="", ms=13 if marker == "*" else 10, mfc=colour,
                              mec="black", mew=1.4, label=label.lower()))
        labels.insert(0, (label, (x, y), "black"))
        marks.append((x, y))
    marks.extend((a, b) for _, (a, b), _ in labels)

    # a margin around the map, so markers and labels of points on its edge stay inside the frame
    _margin(ax)
    decorations = []
    if fr.georeferenced:
        load = corner_load(ax, np.array(pts + marks) if pts + marks else np.empty((0, 2)))
        bar_loc = min(("lower left", "lower right"), key=lambda k: load[k])
        n_loc = min(("upper right", "upper left"), key=lambda k: load[k])
        decorations.append(scale_bar(ax, fr, bar_loc))
        decorations.extend(north_arrow(ax, n_loc))

    # caption
    cost = getattr(mission, "cost", None) if mission is not None else getattr(plan, "cost", None)
    if cost is None and intended is not None and len(intended) > 1:
        cost = graph.path_cost(intended)
    obs_reward = getattr(plan, "obs_reward", None)
    if obs_reward is None and mission is not None:
        first = (getattr(mission, "plans", None) or [None])[0]
        obs_reward = getattr(first, "obs_reward", getattr(mission, "obs_reward", None))
    model = scenario_cost_model(scenario_or_map)
    caption = mission_caption(
        cost=None if cost is None else float(cost), obs_reward=None if obs_reward is None else float(obs_reward),
        lam=None if lam is None else float(lam),
        replans=None if mission is None else int(getattr(mission, "replans", len(replan_nodes))),
        reached=None if mission is None else bool(getattr(mission, "reached", True)),
        steps=None if mission is None else getattr(mission, "steps", None), unit=cost_unit(model))
    if waypoints:
        caption += " · " + tour_caption(waypoints, getattr(mission, "waypoint_steps", None), mission is not None)
    if terrain is not None and route is not None and len(route) and tuple(graph.grid_shape or shape) == shape:
        f = route_figures(terrain, graph, route, cost_model=model)
        caption += (f"\n{'walked' if walked is not None and len(walked) else 'intended'} route: "
                    f"{format_length(f.length_m)} · +{f.ascent_m:,.0f} m / -{f.descent_m:,.0f} m · "
                    f"max slope {f.max_slope_deg:.1f}° · {format_duration(f.time_s)} walking (Tobler)")
    ax.set_title(f"{title or name or 'Mission preview'}\n{caption}", fontsize=11)
    if legend and handles:
        outside_legend(ax, handles, legend)
    place_labels(ax, group_replans(ax, labels), avoid_xy=marks, avoid_artists=decorations, soft_xy=pts)
    return ax


def _margin(ax, pad_pt=15.0):
    """Widen the limits so every marker (display radius up to ``pad_pt``) sits inside the frame.

    At least 3.5 % of the extent on each side, for labels of points on the map's edge.
    """
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ax.apply_aspect()
    bbox = ax.get_window_extent()
    px = pad_pt * ax.figure.dpi / 72.0
    mx = max(0.035 * (x1 - x0), px * (x1 - x0) / max(bbox.width - 2 * px, 1.0))
    my = max(0.035 * (y1 - y0), px * (y1 - y0) / max(bbox.height - 2 * px, 1.0))
    ax.set_xlim(x0 - mx, x1 + mx)
    ax.set_ylim(y0 - my, y1 + my)
