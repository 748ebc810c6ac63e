"""Routes out to GPS units: GPX 1.1 (with gpxpy).

The points are :mod:`terrainnav.export`'s own (WGS 84 lon/lat of the cell
centres, DEM elevation), so a GPX file and a GeoJSON file of the same route
agree to the last decimal; :mod:`terrainnav.export` also gives these
functions under its own name.
"""

from __future__ import annotations

import math

import numpy as np

from ._io import jsonable
from .export import _collect, _write_text, route_description


def _gpx_point(cls, lon, lat, z, **kw):
    """A gpxpy point at 7 decimals of a degree, ``ele`` at 2 decimals of a metre (none where NaN)."""
    return cls(latitude=round(float(lat), 7), longitude=round(float(lon), 7),
               elevation=round(float(z), 2) if math.isfinite(z) else None, **kw)


def gpx_route(terrain, graph, route_nodes, *, start, goal, vantage=(), name="terrainnav route",
              properties=None) -> str:
    """The GPX 1.1 document :func:`write_gpx` writes, as text (without the XML declaration)."""
    import gpxpy.gpx as gpx

    from . import __version__

    model = (properties or {}).get("cost_model")
    route, start, goal, vps, pts, summary, steps = _collect(terrain, graph, route_nodes, start, goal, vantage, model)
    props = {**summary, **jsonable(dict(properties or {}))}
    desc = route_description(props)
    doc = gpx.GPX()
    doc.creator = f"terrainnav {__version__}"
    doc.name, doc.description = name, desc
    lon, lat, z = pts["route"]
    all_lon = np.concatenate([lon, [p[0] for p in (pts["start"], pts["goal"], *pts["vantage"])]])
    all_lat = np.concatenate([lat, [p[1] for p in (pts["start"], pts["goal"], *pts["vantage"])]])
    doc.bounds = gpx.GPXBounds(round(float(all_lat.min()), 7), round(float(all_lat.max()), 7),
                               round(float(all_lon.min()), 7), round(float(all_lon.max()), 7))

    def where(step):
        return "off the route" if step is None else f"step {step}"

    doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *pts["start"], name="Start", symbol="Flag, Green",
                                    description=f"node {start}, {where(steps.get(start))}", type="start"))
    doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *pts["goal"], name="Goal", symbol="Flag, Red",
                                    description=f"node {goal}, {where(steps.get(goal))}", type="goal"))
    for i, ((node, step, extra), p) in enumerate(zip(vps, pts["vantage"])):
        more = f", reveals {extra['edges_revealed']} edges first" if "edges_revealed" in extra else ""
        doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *p, name=f"V{i + 1}", symbol="Summit", type="vantage",
                                        description=f"vantage point: node {node}, {where(step)}{more}"))
    trk = gpx.GPXTrack(name=name, description=desc)
    trk.type = "route"
    seg = gpx.GPXTrackSegment()
    seg.points.extend(_gpx_point(gpx.GPXTrackPoint, a, b, c) for a, b, c in zip(lon, lat, z))
    trk.segments.append(seg)
    doc.tracks.append(trk)
    text = doc.to_xml(version="1.1")
    return text.split("?>", 1)[1].strip() if text.startswith("<?xml") else text


def gpx_text(terrain, graph, route_nodes, **kw) -> str:
    """The whole GPX file :func:`write_gpx` writes: XML declaration, then :func:`gpx_route`."""
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + gpx_route(terrain, graph, route_nodes, **kw) + "\n"


def write_gpx(path, terrain, graph, route_nodes, *, start, goal, vantage=(), name="terrainnav route",
              properties=None):
    """Write a route as a GPX 1.1 track with waypoints (gpxpy), atomically.

    The track has one ``trkpt`` per route node, in order, with ``ele`` in
    metres; waypoints ``Start``, ``Goal`` and ``V1``, ``V2``... (vantage points)
    carry ``ele``, ``name``, ``desc``, a Garmin ``sym`` and a ``type``.
    Arguments as :func:`write_geojson`; ``name`` names the track.

    Returns
    -------
    str
        The document written.
    """
    text = gpx_text(terrain, graph, route_nodes, start=start, goal=goal, vantage=vantage, name=name,
                    properties=properties)
    _write_text(path, text, "GPX")
    return text
