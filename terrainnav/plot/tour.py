"""A tour on a preview: its waypoints ``W1``, ``W2``... and the number of each leg.

Waypoints are white squares with a thick black edge (labelled ``W1``,
``W2``... by :func:`~terrainnav.plot.decorations.place_labels`); each leg's
number sits in a white disc on the route, at the leg's middle node, so the
order of a day reads off the map even where legs cross or retrace.
"""

from __future__ import annotations

#: Leg numbers' text: bold, and large enough to read on a field-scale map.
LEG_FONT = 9.5
#: Marker area (points^2) of a waypoint.
WAYPOINT_SIZE = 130
#: Leg numbers are shown on routes with at most this many legs (beyond, the legend says why they are left out).
MAX_LEG_NUMBERS = 40
#: Where leg numbers sit on the axes: the text object's ``gid``.
LEG_GID = "terrainnav-leg"


def draw_tour(ax, xy, route, waypoints, goal, steps=None):
    """Draw the waypoints and leg numbers of ``route`` on ``ax``.

    Parameters
    ----------
    ax : matplotlib Axes
    xy : callable
        Node ids -> (x, y) plot coordinates.
    route : array of int or None
        The route whose legs are numbered (the walked one when flown, else the intended).
    waypoints : sequence of int
        The tour's waypoints, in visiting order.
    goal : int
        The tour's goal.
    steps : sequence of int, optional
        Steps of ``route`` at which each waypoint was reached (a mission's
        ``waypoint_steps``); found on the route when None.

    Returns
    -------
    (labels, marks, handles)
        Point labels for :func:`~terrainnav.plot.decorations.place_labels`,
        marker positions labels must keep clear of, and legend handles.
    """
    import matplotlib.patheffects as pe
    from matplotlib.lines import Line2D

    from ..legs import route_legs

    waypoints = [int(w) for w in waypoints]
    labels, marks, handles = [], [], []
    if not waypoints:
        return labels, marks, handles
    x, y = xy(waypoints)
    ax.scatter(x, y, marker="s", s=WAYPOINT_SIZE, facecolor="white", edgecolor="black", lw=2.2, zorder=6.8)
    handles.append(Line2D([], [], marker="s", ls="", ms=10, mfc="white", mec="black", mew=2.2,
                          label=f"waypoint W1–W{len(waypoints)}, in visiting order" if len(waypoints) > 1
                          else "waypoint W1"))
    labels += [(f"W{i + 1}", (a, b), "black") for i, (a, b) in enumerate(zip(x, y))]
    marks += list(zip(x, y))
    if route is None or len(route) < 2:
        return labels, marks, handles
    legs = route_legs(route, waypoints, goal, steps)
    if len(legs) > MAX_LEG_NUMBERS:
        handles.append(Line2D([], [], ls="", label=f"{len(legs)} legs (too many to number)"))
        return labels, marks, handles
    halo = [pe.withStroke(linewidth=2.5, foreground="white")]
    for leg in legs:
        nodes = leg.nodes(route)
        mid = int(nodes[len(nodes) // 2])
        (mx,), (my,) = xy([mid])
        ax.text(mx, my, str(leg.number), ha="center", va="center", fontsize=LEG_FONT, fontweight="bold",
                color="black", zorder=8, gid=LEG_GID, path_effects=halo,
                bbox=dict(boxstyle="circle,pad=0.25", fc="white", ec="black", lw=1.3))
        marks.append((mx, my))
    handles.append(Line2D([], [], marker="o", ls="", ms=13, mfc="white", mec="black", mew=1.3,
                          label=f"leg number (1–{len(legs)}, at the leg's middle)" if len(legs) > 1
                          else "leg number"))
    return labels, marks, handles


def leg_numbers(ax) -> list:
    """The leg numbers :func:`draw_tour` put on ``ax``, as ``(number, x, y)`` (for checks)."""
    return [(int(t.get_text()), *t.get_position()) for t in ax.texts if t.get_gid() == LEG_GID]


def tour_caption(waypoints, steps=None, flown=False) -> str:
    """The preview caption's part about a tour ('' without waypoints).

    >>> tour_caption([4, 9, 2])
    '3 waypoints, 4 legs'
    >>> tour_caption([4, 9, 2], steps=[3, 8], flown=True)
    '3 waypoints, 2 reached'
    """
    n = len(waypoints)
    if not n:
        return ""
    if flown:
        return f"{n} waypoint{'s' if n > 1 else ''}, {len(steps or ())} reached"
    return f"{n} waypoint{'s' if n > 1 else ''}, {n + 1} legs"
