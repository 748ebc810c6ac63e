"""What a map holds, and whether it rewards looking: the numbers ``info`` and ``preview`` print.

:func:`map_summary` describes a :class:`~terrainnav.map.Map` (grid, graph,
costs, georeferencing, visibility and its best vantage points) as a JSON-ready
dict, :func:`format_map_summary` as text; :func:`looking_for_map` asks the
tuner whether a trip across the map gains from looking.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .costs import cost_unit

#: How many vantage points ``info`` lists.
TOP_VANTAGE = 10


def map_summary(m, path=None, top=TOP_VANTAGE) -> dict:
    """A JSON-ready summary of a :class:`~terrainnav.map.Map`.

    Keys: ``file``, ``grid`` ``[H, W]``, ``valid_cells``, ``nodes``, ``edges``,
    ``connectivity``, ``cost`` (variant, min, mean, max over directed edges),
    ``crs``, ``bounds`` ``[left, bottom, right, top]`` (map units) and
    ``lonlat_bounds`` ``[west, south, east, north]``, ``cell_size_m``
    ``[row, col]``, ``height_range``, ``elevation_m`` (min, max), ``source``,
    and ``visibility`` (None, or its model, mean/max visible edges per node
    and the ``top`` best vantage points: node, row, col, lon, lat, count
    (edges it sees), in the order of the greedy cover of cells
    (:func:`terrainnav.vantage_cover.ranked_nodes`; without a visibility model,
    or when its counting pass is too costly, the greedy cover of edges of
    :func:`terrainnav.vantage.best_vantage_points`), as ``preview`` draws them.
    """
    t, g, v = m.terrain, m.graph, m.visibility
    cost = g.cost
    elev = t.elevation[t.valid]
    out = {
        "file": None if path is None else str(path),
        "grid": list(t.shape),
        "valid_cells": int(t.valid.sum()),
        "nodes": g.n_nodes,
        "edges": g.n_edges,
        "connectivity": m.meta.get("connectivity"),
        "cost": {"variant": m.meta.get("cost"), "unit": cost_unit(m.meta.get("cost")),
                 "min": float(cost.min()) if len(cost) else None,
                 "mean": float(cost.mean()) if len(cost) else None,
                 "max": float(cost.max()) if len(cost) else None},
        "crs": t.crs,
        "bounds": None if t.transform is None else list(t.bounds),
        "lonlat_bounds": None,
        "cell_size_m": list(t.cell_size),
        "height_range": None if t.height_range is None else list(t.height_range),
        "elevation_m": {"min": float(elev.min()), "max": float(elev.max())},
        "source": t.source,
        "visibility": None,
    }
    lonlat = t.transform is not None and t.crs is not None
    if lonlat:
        from .georef import lonlat_bounds

        out["lonlat_bounds"] = list(lonlat_bounds(t))
    if v is not None and not full_rows_affordable(m):
        model = m.visibility_model
        out["visibility"] = {"model": None if model is None else model.model,
                             "observer_height": None if model is None else model.observer_height,
                             "max_range": None if model is None else model.max_range,
                             "range_units": None if model is None else model.range_units,
                             "stored": False, "mean_visible_edges": None, "max_visible_edges": None,
                             "vantage_points": None,
                             "note": f"computed on demand; counting every node's view would test about "
                                     f"{full_row_work(m):.2g} sight lines, so it is left out "
                                     f"(store the matrix with build-graph --store-visibility always)"}
        return out
    if v is not None:
        counts = v.counts()
        from .vantage_cover import ranked_nodes

        ranked = ranked_nodes(m, top)  # the greedy cover of cells, as preview draws it
        if ranked is None:  # no model, or its counting pass too costly: the greedy cover of edges, as preview
            from .vantage import best_vantage_points

            ranked = [node for node, _, _ in best_vantage_points(v, top, g)]
        order = np.asarray(ranked, dtype=np.int64)
        best = []
        rc = g.node_rc
        if lonlat and rc is not None and len(order):
            from .georef import cell_lonlat

            lon, lat = cell_lonlat(t, rc[order, 0], rc[order, 1])
        for i, node in enumerate(order):
            rec = {"node": int(node), "row": None, "col": None, "lon": None, "lat": None,
                   "count": int(counts[node])}
            if rc is not None:
                rec["row"], rec["col"] = int(rc[node, 0]), int(rc[node, 1])
                if lonlat:
                    rec["lon"], rec["lat"] = float(lon[i]), float(lat[i])
            best.append(rec)
        out["visibility"] = {**{k: v.meta.get(k) for k in ("model", "observer_height", "max_range", "range_units")},
                             "stored": not v.is_lazy,
                             "mean_visible_edges": float(counts.mean()),
                             "max_visible_edges": int(counts.max()),
                             "vantage_points": best}
    return out


#: On-demand visibility: every node's full view is counted only below this many sight-line tests.
FULL_ROW_WORK = 1e8


def full_row_work(m) -> float:
    """Sight lines to test for every node's full view (0 when the matrix is stored)."""
    v = m.visibility
    if v is None or not v.is_lazy:
        return 0.0
    model = m.visibility_model
    t = m.terrain
    H, W = t.shape
    if model is None or model.max_range is None:
        cells = H * W
    else:
        cs = t.cell_size if model.range_units == "m" else (1.0, 1.0)
        cells = min(H, 2 * model.max_range / cs[0] + 1) * min(W, 2 * model.max_range / cs[1] + 1)
    return float(m.graph.n_nodes) * float(cells)


def full_rows_affordable(m) -> bool:
    """Whether every node's full view can be computed for a summary (stored, or cheap enough)."""
    return full_row_work(m) <= FULL_ROW_WORK


def _g(x, digits=6):
    return "-" if x is None else f"{x:.{digits}g}"


def format_map_summary(s: dict) -> str:
    """The text form of :func:`map_summary` (what ``terrainnav info`` prints)."""
    h, w = s["grid"]
    c = s["cost"]
    conn = f", {s['connectivity']}-connected" if s["connectivity"] else ""
    lines = []
    if s["file"]:
        lines.append(f"map           {s['file']}")
    lines += [
        f"grid          {h} x {w} cells ({s['valid_cells']} with data)",
        f"graph         {s['nodes']} nodes, {s['edges']} undirected edges{conn}",
        f"cost          {c['variant'] or 'custom'}: min {_g(c['min'], 4)}, mean {_g(c['mean'], 4)}, "
        f"max {_g(c['max'], 4)}{' s' if c.get('unit') == 's' else ''} per directed edge",
        f"CRS           {s['crs'] or 'none'}",
    ]
    if s["bounds"]:
        l, b, r, t = s["bounds"]
        lines.append(f"bounds        x {l:.8g} .. {r:.8g}, y {b:.8g} .. {t:.8g}")
    if s["lonlat_bounds"] and s["crs"] != "EPSG:4326":
        wst, sth, est, nth = s["lonlat_bounds"]
        lines.append(f"lon/lat       lon {wst:.6f} .. {est:.6f}, lat {sth:.6f} .. {nth:.6f}")
    lines.append(f"cell size     {s['cell_size_m'][0]:.2f} m x {s['cell_size_m'][1]:.2f} m (row x col)")
    hr = s["height_range"]
    e = s["elevation_m"]
    lines.append(f"heights       {'normalised to [%g, %g]' % tuple(hr) if hr else 'metres'}; "
                 f"elevation {e['min']:.6g} .. {e['max']:.6g} m")
    lines.append(f"source        {s['source'] or '-'}")
    vis = s["visibility"]
    if vis is None:
        lines.append("visibility    none")
    else:
        units = vis.get("range_units") or "cells"
        rng = "unlimited" if vis["max_range"] is None else f"{vis['max_range']:g} {units}"
        if vis.get("note"):
            lines.append(f"visibility    {vis['model'] or 'custom'} (observer {_g(vis['observer_height'])} m, "
                         f"range {rng}): {vis['note']}")
            return "\n".join(lines)
        lines.append(f"visibility    {vis['model'] or 'custom'} (observer {_g(vis['observer_height'])} m, "
                     f"range {rng}): mean {vis['mean_visible_edges']:.1f}, max {vis['max_visible_edges']} "
                     f"visible edges per node")
        lines.append(f"vantage points (top {len(vis['vantage_points'])}):")
        geo = any(p["lon"] is not None for p in vis["vantage_points"])
        lines.append("  rank   node   row   col" + ("         lon        lat" if geo else "") + "  visible")
        for i, p in enumerate(vis["vantage_points"], 1):
            rc = f"{_g(p['row']):>5} {_g(p['col']):>5}"
            ll = f" {p['lon']:11.6f} {p['lat']:10.6f}" if geo else ""
            lines.append(f"  {i:>4} {p['node']:>6} {rc}{ll}  {p['count']:>7}")
    return "\n".join(lines)


def looking_for_map(m, *, start="top-right", goal="bottom-left", point_mode="rowcol", p=0.5, trials=16,
                    budget=30.0, tune=True, seed=0) -> dict:
    """:func:`terrainnav.tuning.looking_report` for a trip ``start`` -> ``goal`` across
    the map ``m`` past the three terrain ovals (:func:`terrainnav.sources.scenario_from_map`),
    with the nodes, ``p_estimate`` and the number of obstacles added."""
    from .sources import scenario_from_map
    from .tuning import looking_report

    scenario = scenario_from_map(m, start, goal, point_mode=point_mode or "rowcol", terrain_ovals=True, p=p,
                                 seed=seed, name="map")
    rep = looking_report(scenario, p=p, tune=tune, trials=trials, budget=budget, seed=seed)
    rep.update(start=scenario.start, goal=scenario.goal, p_estimate=p, obstacles=scenario.n_obstacles)
    return rep


def map_info(path, *, looking=None) -> dict:
    """:func:`map_summary` of the map file ``path`` (what ``terrainnav info`` reports); with
    ``looking`` (keywords of :func:`looking_for_map`) also its ``"looking"`` report."""
    from .map import load_map

    m = load_map(path)
    s = map_summary(m, path)
    if looking is not None:
        s["looking"] = looking_for_map(m, **looking)
    return s


def format_map_info(s: dict) -> str:
    """The text of :func:`map_info`: :func:`format_map_summary`, then the looking report if any."""
    from .tuning import format_looking

    text = format_map_summary(s)
    if s.get("looking") is not None:
        text += "\n" + "\n".join(format_looking(s["looking"]))
    return text


def visibility_preview(path, out, *, k=5, looking=None) -> dict:
    """Draw the visibility summary of the map file ``path`` into the image ``out``
    (what ``terrainnav preview`` does) and return the numbers behind it.

    Returns :func:`terrainnav.vantage.visibility_stats` with ``map``, ``image``,
    ``places`` (each vantage point's node, row, col, lon/lat when georeferenced,
    edges seen and edges seen first) and, with ``looking``, the
    :func:`looking_for_map` report.  Everything is computed before the image is
    written, so a failure leaves no file.
    """
    from .map import load_map

    _check_preview_path(out)  # fail before the (slower) drawing
    return visibility_preview_of(load_map(path), path, out, k=k, looking=looking)


def _check_preview_path(out):
    from ._io import check_output_path
    from .errors import InvalidParameterError
    from .route_files import PREVIEW_SUFFIXES

    out = check_output_path(out)
    if out.suffix.lower() not in PREVIEW_SUFFIXES:
        raise InvalidParameterError(f"{out}: preview images are .png, .pdf or .svg, not {out.suffix!r}")
    return out


def visibility_preview_of(m, path, out, *, k=5, looking=None) -> dict:
    """:func:`visibility_preview` of the map ``m`` (named ``path`` in messages and the title)."""
    from . import plot
    from .errors import BudgetExceeded, InvalidMapError
    from .vantage import visibility_stats

    out = _check_preview_path(out)
    if m.visibility is None:
        raise InvalidMapError(f"{path}: the map has no visibility; rebuild it with "
                              f"`terrainnav build-graph DEM -o MAP.npz --visibility gate|los`")
    if not full_rows_affordable(m):
        raise BudgetExceeded(f"{path}: the visibility summary needs every node's view, about "
                             f"{full_row_work(m):.2g} sight lines on demand; rebuild the map with "
                             f"--store-visibility always (or --size / --max-range) to draw it")
    from .vantage_cover import ranked_nodes

    stats = {"map": str(path), "image": str(out),
             **visibility_stats(m.visibility, m.graph, k, nodes=ranked_nodes(m, k))}
    stats["places"] = _places(m, stats["vantage"])
    if looking is not None:
        stats["looking"] = looking_for_map(m, **looking)
    plot.use_file_backend()
    axes = plot.plot_visibility_summary(m, k=k, title=f"{Path(path).name}: visibility summary")
    try:
        plot.save_preview(out, axes[0])
    finally:
        plot.close(axes[0])
    return stats


def _places(m, vantage) -> list:
    """Row/col (and lon/lat when georeferenced) of each ``(node, new, total)`` vantage point."""
    g, t = m.graph, m.terrain
    nodes = [v for v, _, _ in vantage]
    places = [{"node": v, "new": new, "sees": tot, "row": int(g.node_rc[v, 0]), "col": int(g.node_rc[v, 1])}
              for v, new, tot in vantage]
    if nodes and t.transform is not None and t.crs:
        from .georef import cell_lonlat

        lon, lat = cell_lonlat(t, g.node_rc[nodes, 0], g.node_rc[nodes, 1])
        for p, a, b in zip(places, lon, lat):
            p["lon"], p["lat"] = float(a), float(b)
    return places


def format_visibility_preview(stats: dict) -> str:
    """The text of :func:`visibility_preview` (what ``terrainnav preview`` prints)."""
    from .tuning import format_looking

    lines = [f"wrote {stats['image']}",
             f"edges seen per node beyond its own: median {stats['far_median']:g}, "
             f"90% {stats['far_p90']:g}, 99% {stats['far_p99']:g}, max {stats['far_max']}",
             f"best 1% of nodes see {stats['top1_over_median']:.1f}x the median; "
             f"{len(stats['vantage'])} vantage points see {100 * stats['coverage_k']:.0f}% of all edges"]
    for i, p in enumerate(stats["places"]):
        where = f"row {p['row']}, col {p['col']}"
        if p.get("lon") is not None:
            where += f", lon {p['lon']:.6f}, lat {p['lat']:.6f}"
        lines.append(f"  V{i + 1}: node {p['node']} ({where}) sees {p['sees']} edges, {p['new']} new")
    if stats.get("looking") is not None:
        lines += format_looking(stats["looking"])
    return "\n".join(lines)
