"""The files of a planned route: a preview image, GeoJSON, GPX and KML, written all or none.

:func:`check_route_outputs` refuses, before any planning, paths that cannot be
written and exports the map cannot make; :func:`write_route_outputs` builds
every document first, writes each to a temporary file beside its target and
renames them only when all are written, so a failure leaves none behind.
"""

from __future__ import annotations

from pathlib import Path

from .errors import InvalidParameterError

#: Image formats of ``preview``.
PREVIEW_SUFFIXES = (".png", ".pdf", ".svg")

#: File name endings of the route exports, per option.
EXPORT_SUFFIXES = {"--geojson": (".geojson", ".json"), "--gpx": (".gpx",), "--kml": (".kml",)}


def check_route_outputs(scenario, *, preview=None, geojson=None, gpx=None, kml=None):
    """Refuse output paths that cannot be written and exports the scenario's map cannot make.

    Raises ``FileNotFoundError`` / ``IsADirectoryError`` (naming the option and
    path) for a missing folder or a folder given as a file, and
    :class:`~terrainnav.errors.InvalidParameterError` for a preview that is not
    .png/.pdf/.svg, a GeoJSON file not named .geojson/.json or a GPX file not
    named .gpx, GeoJSON/GPX on a map that is not georeferenced, or a
    preview of a graph without a grid.
    """
    from ._io import check_output_path

    given = [Path(p).resolve() for p in (preview, geojson, gpx, kml) if p is not None]
    if len(set(given)) < len(given):
        raise InvalidParameterError("--preview, --geojson, --gpx and --kml must name different files")
    for opt, path in (("--preview", preview), ("--geojson", geojson), ("--gpx", gpx), ("--kml", kml)):
        if path is None:
            continue
        try:
            p = check_output_path(path)
        except OSError as err:
            raise type(err)(f"{opt} {err}") from err
        if opt == "--preview" and p.suffix.lower() not in PREVIEW_SUFFIXES:
            raise InvalidParameterError(f"{opt} {path}: preview images are .png, .pdf or .svg")
        if opt != "--preview" and p.suffix.lower() not in EXPORT_SUFFIXES[opt]:
            raise InvalidParameterError(f"{opt} {path}: the file name must end in "
                                        f"{' or '.join(EXPORT_SUFFIXES[opt])}")
    if geojson is not None or gpx is not None or kml is not None:
        t = scenario.terrain
        if t is None or t.transform is None or not t.crs or scenario.graph.node_rc is None:
            opt = "--geojson" if geojson is not None else "--gpx" if gpx is not None else "--kml"
            lacks = "scenario has no terrain" if t is None else \
                "map has no " + ("transform" if t.transform is None else "CRS")
            raise InvalidParameterError(f"{opt} needs a georeferenced map (a grid with an affine transform and a CRS); "
                                        f"this {lacks}")
    if preview is not None and scenario.graph.node_rc is None:
        raise InvalidParameterError("--preview needs a grid map (nodes with row, col)")


def route_vantage(scenario, plan, mission, k=3) -> list:
    """The vantage points ``V1``, ``V2``... of a route's preview and exports: ``(step, node, edges)``.

    Those of the walked route when a mission was flown (among the nodes the
    mission counted as vantage points), else of the intended route; the ``k``
    best of :func:`terrainnav.vantage.route_vantage_points`, in walking order.
    """
    from .vantage import route_vantage_points

    if scenario.visibility is None:
        return []
    route = mission.path if mission is not None else plan.path
    return route_vantage_points(scenario.graph, scenario.visibility, route, k=k,
                                candidates=(mission.vantage_points or None) if mission is not None else None)


def tour_of(scenario, mission) -> dict:
    """``waypoints`` and ``waypoint_steps`` of the route exported: the mission's when flown
    (the order flown, the steps each was reached at), else the scenario's (steps found on the intended route)."""
    if mission is not None and getattr(mission, "waypoints", None) is not None:
        return {"waypoints": tuple(mission.waypoints), "waypoint_steps": tuple(mission.waypoint_steps)}
    return {"waypoints": tuple(scenario.waypoints), "waypoint_steps": None}


def write_route_outputs(scenario, plan, mission, lam, *, preview=None, geojson=None, gpx=None, kml=None,
                        title=None) -> list:
    """Write the preview image and route exports asked for; returns the paths written.

    The route exported is the mission's walked route when a mission was flown,
    else the plan's intended route; its vantage points are the three best of
    :func:`terrainnav.vantage.route_vantage_points`.  A tour's waypoints and
    legs (:func:`tour_of`) go into every file: ``wpt`` and one ``trkseg`` per
    leg in GPX, points and leg lines in GeoJSON and KML, numbered in the preview.  GeoJSON and KML also
    carry the obstacles (blocked or possible) and each vantage point's
    first-seen cells as polygons (:mod:`terrainnav.shapes`).
    """
    from . import export, plot
    from ._io import atomic_paths
    from .route_stats import scenario_cost_model

    check_route_outputs(scenario, preview=preview, geojson=geojson, gpx=gpx, kml=kml)
    route = mission.path if mission is not None else plan.path
    vps = route_vantage(scenario, plan, mission)
    props = {"lambda": lam, "agent": mission.agent if mission is not None else f"lambda={lam:g}",
             "route": "walked" if mission is not None else "intended",
             "plan_cost": plan.cost, "obs_reward": plan.obs_reward}
    model = scenario_cost_model(scenario)
    if model is not None:
        props["cost_model"] = model
    if mission is not None:
        props.update(replans=mission.replans, reached=mission.reached, status=mission.status)
    kw = dict(start=scenario.start, goal=scenario.goal, vantage=vps, properties=props)
    tour = tour_of(scenario, mission)
    kw.update(tour)
    texts = {}  # every document is built (and so checked) before any file is opened
    if geojson is not None or kml is not None:
        from .kml import kml_text
        from .shapes import obstacle_shapes, viewshed_shapes

        t, g = scenario.terrain, scenario.graph
        blocked = () if mission is None else getattr(mission, "blocked", ()) or ()
        areas = [{"kind": "obstacle", **o} for o in obstacle_shapes(t, g, scenario.obstacles, blocked)]
        areas += [{"kind": "viewshed", **v} for v in viewshed_shapes(t, g, vps)]
        doc = export.geojson_route(t, g, route, areas=areas, **kw)
        if geojson is not None:
            texts[geojson] = export.geojson_text(doc)
        if kml is not None:
            texts[kml] = kml_text(doc, name=title or "terrainnav route",
                                  description=export.route_description(doc["features"][0]["properties"]))
    if gpx is not None:
        texts[gpx] = export.gpx_text(scenario.terrain, scenario.graph, route, name=title or "terrainnav route", **kw)
    paths = ([preview] if preview is not None else []) + list(texts)
    with atomic_paths(paths) as tmps:
        tmp_of = dict(zip(paths, tmps))
        if preview is not None:
            plot.use_file_backend()
            ax = plot.plot_mission(scenario, plan=plan, mission=mission, lam=lam, title=title, **tour)
            try:
                plot.save_preview(tmp_of[preview], ax)
            finally:
                plot.close(ax)
        for path, text in texts.items():
            try:
                with open(tmp_of[path], "w", encoding="utf-8") as fh:
                    fh.write(text)
            except OSError as err:
                raise OSError(f"{path}: cannot write ({err.strerror or err})") from err
    return paths
