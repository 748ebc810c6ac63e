"""Where to stand: the --within areas of ``terrainnav vantage`` in every coordinate form a GIS writes.

The oracle of each area is a box drawn by hand in rows and columns: a node is
inside when its row and column are in the box's ranges.  The box's corners lie
on cell edges, half a cell from every centre, so a polygon drawn in another
CRS (straight edges there) picks the same nodes.
"""

import numpy as np
import pytest

from terrainnav.errors import InvalidParameterError
from terrainnav.georef import to_lonlat
from terrainnav.graph import grid_graph
from terrainnav.terrain import Terrain
from terrainnav.vantage_cover import within_mask

#: UTM 17N, 30 m cells.
UTM = (30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0)
ROWS, COLS = (2, 6), (3, 8)  # the box: rows 2..5, columns 3..7


@pytest.fixture(scope="module")
def grid():
    z = np.arange(10 * 12, dtype=np.float64).reshape(10, 12)
    z[3, 4] = np.nan  # a cell without data inside the box: no node there
    t = Terrain.from_array(z, cell_size=(30.0, 30.0), crs="EPSG:32617", transform=UTM)
    g = grid_graph(t, 8)
    rc = g.node_rc
    want = (rc[:, 0] >= ROWS[0]) & (rc[:, 0] < ROWS[1]) & (rc[:, 1] >= COLS[0]) & (rc[:, 1] < COLS[1])
    return t, g, want


def _box_xy():
    x0, x1 = UTM[2] + 30.0 * COLS[0], UTM[2] + 30.0 * COLS[1]
    y0, y1 = UTM[5] - 30.0 * ROWS[1], UTM[5] - 30.0 * ROWS[0]
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]


def _polygon(ring, **top):
    return {"type": "FeatureCollection", **top,
            "features": [{"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}


def _lonlat(ring):
    lon, lat = to_lonlat("EPSG:32617", [p[0] for p in ring], [p[1] for p in ring])
    return [[float(a), float(b)] for a, b in zip(lon, lat)]


def test_every_coordinate_form_picks_the_box(grid):
    t, g, want = grid
    assert want.sum() == 4 * 5 - 1
    rowcol = [[ROWS[0], COLS[0]], [ROWS[0], COLS[1]], [ROWS[1], COLS[1]], [ROWS[1], COLS[0]], [ROWS[0], COLS[0]]]
    xy = _box_xy()
    forms = {
        "rowcol": _polygon(rowcol, coords="rowcol"),
        "xy": _polygon(xy, coords="xy"),
        "lon/lat (GeoJSON's default)": _polygon(_lonlat(xy)),
        # what QGIS / ogr2ogr write for a layer saved in the map's CRS, or in another one
        "crs member, the map's CRS": _polygon(xy, crs={"type": "name",
                                                       "properties": {"name": "urn:ogc:def:crs:EPSG::32617"}}),
        "crs member, CRS84": _polygon(_lonlat(xy), crs={"type": "name",
                                                        "properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}}),
        "crs member, EPSG:4326": _polygon(_lonlat(xy), crs={"type": "name", "properties": {"name": "EPSG:4326"}}),
        "bare Polygon": {"type": "Polygon", "coordinates": [rowcol], "coords": "rowcol"},
    }
    for name, doc in forms.items():
        assert np.array_equal(within_mask(t, g, doc), want), name


def test_a_lonlat_map_takes_a_utm_area():
    # the same cells on a lon/lat grid: its centres are reprojected into the area's CRS
    lon0, lat0 = -81.0, 36.1
    d = 0.0005
    t = Terrain.from_array(np.zeros((8, 8)), cell_size=(55.0, 45.0), crs="EPSG:4326",
                           transform=(d, 0.0, lon0, 0.0, -d, lat0))
    g = grid_graph(t, 4)
    from terrainnav.georef import from_lonlat

    lon = [lon0 + 2 * d, lon0 + 5 * d, lon0 + 5 * d, lon0 + 2 * d, lon0 + 2 * d]
    lat = [lat0 - 6 * d, lat0 - 6 * d, lat0 - 1 * d, lat0 - 1 * d, lat0 - 6 * d]
    x, y = from_lonlat("EPSG:32617", lon, lat)
    doc = _polygon([[float(a), float(b)] for a, b in zip(x, y)],
                   crs={"type": "name", "properties": {"name": "EPSG:32617"}})
    rc = g.node_rc
    want = (rc[:, 0] >= 1) & (rc[:, 0] < 6) & (rc[:, 1] >= 2) & (rc[:, 1] < 5)
    assert np.array_equal(within_mask(t, g, doc), want)


@pytest.mark.parametrize("doc, needle", [
    (_polygon(_box_xy()), "\"coords\": \"xy\" (or a 'crs' member"),  # map metres read as lon/lat
    (_polygon(_box_xy(), coords="xy", crs={"type": "name", "properties": {"name": "EPSG:32617"}}),
     "'coords' or 'crs', not both"),
    (_polygon(_box_xy(), crs={"type": "link", "properties": {"href": "x.prj"}}), "'crs' must be"),
    (_polygon(_box_xy(), crs={"type": "name", "properties": {"name": ""}}), "'crs' must be"),
    (_polygon(_box_xy(), crs="EPSG:32617"), "'crs' must be"),
    (_polygon(_box_xy(), crs={"type": "name", "properties": {"name": "not a crs"}}), "'crs' 'not a crs'"),
    (_polygon(_box_xy(), crs={"type": "name", "properties": {"name": "EPSG:3857"}}), "in EPSG:3857?"),
    ({"type": "FeatureCollection", "features": []}, "non-empty list"),
    ({"type": "Point", "coordinates": [0, 0]}, "expected a GeoJSON Polygon"),
])
def test_refusals(grid, doc, needle):
    t, g, _ = grid
    with pytest.raises(InvalidParameterError) as err:
        within_mask(t, g, doc, src="area.geojson")
    msg = str(err.value)
    assert needle in msg and msg.startswith("area.geojson: ") and "\n" not in msg and len(msg) <= 300, msg


def test_an_area_in_a_crs_needs_a_georeferenced_map():
    t = Terrain.from_array(np.zeros((4, 4)))
    doc = _polygon(_box_xy(), crs={"type": "name", "properties": {"name": "EPSG:32617"}})
    with pytest.raises(InvalidParameterError, match="no georeferencing"):
        within_mask(t, grid_graph(t, 4), doc)
