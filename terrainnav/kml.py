"""Routes out to Google Earth: KML 2.2 with the route, its waypoints, obstacles and viewsheds.

The document holds, in folders: the route (a ``LineString`` of
``lon,lat,elevation`` clamped to the ground, its figures in the
description), a tour's legs (one ``LineString`` each, alternating two
colours), the start, the waypoints ``W1``, ``W2``..., the goal and the
vantage points ``V1``, ``V2``... as ``Placemark`` points, the obstacles as
polygons (blocked filled, possible outlined) and each vantage point's
first-seen cells as a polygon in its colour.  Built with :mod:`xml.etree.ElementTree` from what
:mod:`terrainnav.export` and :mod:`terrainnav.shapes` compute, so the
positions are the GeoJSON and GPX exports' own.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

#: The KML 2.2 namespace.
KML_NS = "http://www.opengis.net/kml/2.2"
#: Route properties carried as the route placemark's ``ExtendedData``.
ROUTE_DATA = ("length_m", "length_3d_m", "ascent_m", "descent_m", "max_slope_deg", "time_s", "cost", "cost_unit",
              "cost_model", "steps", "lambda", "replans", "status")

# KML colours are aabbggrr: Okabe-Ito blue, black, vermillion, and the vantage colours.
_STYLES = {
    "route": ("line", "ffb27200", 4), "start": ("icon", "ff739e00", None), "goal": ("icon", "ff009fe6", None),
    "vantage": ("icon", "ffe9b456", None), "waypoint": ("icon", "ffa779cc", None),
    "leg1": ("line", "ffb27200", 5), "leg2": ("line", "ff00d5ff", 5), "blocked": ("poly", "8c005ed5", "ff005ed5"),
    "possible": ("poly", "00005ed5", "ff005ed5"),
}
_VIEW_COLOURS = ("e9b456", "42e4f0", "a779cc", "739e00")  # sky, yellow, purple, green (bbggrr)
_ICONS = {"start": "http://maps.google.com/mapfiles/kml/paddle/grn-circle.png",
          "goal": "http://maps.google.com/mapfiles/kml/paddle/red-stars.png",
          "vantage": "http://maps.google.com/mapfiles/kml/shapes/triangle.png",
          "waypoint": "http://maps.google.com/mapfiles/kml/paddle/purple-square.png"}


def _sub(parent, tag, text=None, **attrib):
    el = ET.SubElement(parent, f"{{{KML_NS}}}{tag}", attrib)
    if text is not None:
        el.text = str(text)
    return el


def _coords(points) -> str:
    out = []
    for p in points:
        lon, lat = float(p[0]), float(p[1])
        z = float(p[2]) if len(p) > 2 and p[2] is not None and math.isfinite(float(p[2])) else None
        out.append(f"{lon:.7f},{lat:.7f}" + ("" if z is None else f",{z:.2f}"))
    return " ".join(out)


def _style(doc, sid, kind, colour, extra):
    st = _sub(doc, "Style", id=sid)
    if kind == "line":
        ls = _sub(st, "LineStyle")
        _sub(ls, "color", colour)
        _sub(ls, "width", extra)
    elif kind == "icon":
        ic = _sub(st, "IconStyle")
        _sub(ic, "color", colour if sid in ("vantage", "waypoint") else "ffffffff")
        _sub(_sub(ic, "Icon"), "href", _ICONS[sid])
    else:
        ls = _sub(st, "LineStyle")
        _sub(ls, "color", extra)
        _sub(ls, "width", 2)
        ps = _sub(st, "PolyStyle")
        _sub(ps, "color", colour)
        _sub(ps, "fill", 0 if colour.startswith("00") else 1)


def _polygon(parent, rings):
    poly = _sub(parent, "Polygon")
    _sub(poly, "tessellate", 1)
    _sub(poly, "altitudeMode", "clampToGround")
    for k, ring in enumerate(rings):
        b = _sub(poly, "outerBoundaryIs" if k == 0 else "innerBoundaryIs")
        _sub(_sub(b, "LinearRing"), "coordinates", _coords(ring))


def kml_text(geojson_doc, *, name="terrainnav route", description=None) -> str:
    """The KML document of a route export (the dict :func:`terrainnav.export.geojson_route` builds).

    The GeoJSON document's features become placemarks: the route line,
    a tour's ``leg`` lines, its points (``start``, ``waypoint``, ``goal``,
    ``vantage``) and its areas (``obstacle``, ``viewshed``).
    """
    ET.register_namespace("", KML_NS)
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(root, "Document")
    _sub(doc, "name", name)
    if description:
        _sub(doc, "description", description)
    for sid, (kind, colour, extra) in _STYLES.items():
        _style(doc, sid, kind, colour, extra)
    for i, c in enumerate(_VIEW_COLOURS):
        _style(doc, f"view{i}", "poly", f"59{c}", f"ff{c}")
    folders = {k: None for k in ("Route", "Legs", "Waypoints", "Obstacles", "Viewsheds")}

    def folder(title):
        if folders[title] is None:
            folders[title] = _sub(doc, "Folder")
            _sub(folders[title], "name", title)
        return folders[title]

    for f in geojson_doc["features"]:
        props, geom = f["properties"], f["geometry"]
        kind = props.get("kind")
        if kind == "route":
            pm = _sub(folder("Route"), "Placemark")
            _sub(pm, "name", f"{props.get('route', '')} route".strip())
            if description:
                _sub(pm, "description", description)
            _sub(pm, "styleUrl", "#route")
            data = _sub(pm, "ExtendedData")
            for key in ROUTE_DATA:
                if props.get(key) is not None:
                    _sub(_sub(data, "Data", name=key), "value", props[key])
            ls = _sub(pm, "LineString")
            _sub(ls, "tessellate", 1)
            _sub(ls, "altitudeMode", "clampToGround")
            _sub(ls, "coordinates", _coords(geom["coordinates"]))
        elif kind == "leg":
            pm = _sub(folder("Legs"), "Placemark")
            _sub(pm, "name", f"leg {props.get('leg')}: {props.get('from')} to {props.get('to')}")
            from .route_stats import format_cost, format_length

            _sub(pm, "description", f"steps {props.get('first_step')} to {props.get('last_step')}, "
                                    f"{format_length(props.get('length_m', 0.0))}, cost "
                                    f"{format_cost(props.get('cost', float('nan')), props.get('cost_unit', '?'))}"
                 + ("" if props.get("complete", True) else f"; {props.get('to')} not reached"))
            _sub(pm, "styleUrl", f"#leg{2 - int(props.get('leg', 1)) % 2}")
            ls = _sub(pm, "LineString")
            _sub(ls, "tessellate", 1)
            _sub(ls, "altitudeMode", "clampToGround")
            _sub(ls, "coordinates", _coords(geom["coordinates"]))
        elif kind in ("start", "goal", "vantage", "waypoint"):
            pm = _sub(folder("Waypoints"), "Placemark")
            title = props.get("name") or kind.capitalize()
            _sub(pm, "name", title)
            step = props.get("step")
            where = ("not reached" if kind == "waypoint" else "off the route") if step is None else f"step {step}"
            elev = props.get("elevation_m")
            _sub(pm, "description", f"{kind}: node {props.get('node')}, {where}"
                 + ("" if elev is None else f", {elev:,.0f} m"))
            _sub(pm, "styleUrl", f"#{kind}")
            pt = _sub(pm, "Point")
            _sub(pt, "altitudeMode", "clampToGround")
            _sub(pt, "coordinates", _coords([geom["coordinates"]]))
        elif kind in ("obstacle", "viewshed"):
            if kind == "obstacle":
                pm = _sub(folder("Obstacles"), "Placemark")
                _sub(pm, "name", f"obstacle {props.get('index')} ({props.get('status')})")
                _sub(pm, "description", f"{props.get('status')} blockage, p = {props.get('p')}, "
                                        f"{props.get('edges')} edges")
                _sub(pm, "styleUrl", "#blocked" if props.get("status") == "blocked" else "#possible")
            else:
                pm = _sub(folder("Viewsheds"), "Placemark")
                _sub(pm, "name", f"seen first from {props.get('name')}")
                _sub(pm, "description", f"cells of the {props.get('edges')} edges {props.get('name')} "
                                        f"(step {props.get('step')}) is the first to see")
                n = int(str(props.get("name", "V1"))[1:] or 1) - 1
                _sub(pm, "styleUrl", f"#view{n % len(_VIEW_COLOURS)}")
            multi = _sub(pm, "MultiGeometry")
            for rings in geom["coordinates"]:
                _polygon(multi, rings)
    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
