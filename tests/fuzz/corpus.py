"""Seed inputs the fuzzer mutates: small valid files of every kind terrainnav reads.

Built once per process (in memory, as bytes or JSON documents) from synthetic
terrains, so the corpus needs no data file and no network.
"""

from __future__ import annotations

import functools
import io
import json
import os
import tempfile
import warnings

import numpy as np

UTM = (30.0, 0.0, 500000.0, 0.0, -30.0, 4000000.0)


def _terrain_z(h=6, w=7):
    r, c = np.mgrid[0:h, 0:w]
    return 100.0 + 3.0 * r + 2.0 * c + 5.0 * np.sin(r * c / 3.0)


def _raster_bytes(z, *, driver="GTiff", dtype="float32", crs="EPSG:32617", transform=UTM, nodata=None, **kw):
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning
    from rasterio.transform import Affine

    ext = {"GTiff": ".tif", "AAIGrid": ".asc"}[driver]
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "seed" + ext)
        with rasterio.Env(GDAL_PAM_ENABLED="NO"), warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(p, "w", driver=driver, width=z.shape[1], height=z.shape[0], count=1, dtype=dtype,
                               crs=crs, transform=Affine(*transform), nodata=nodata, **kw) as ds:
                ds.write(z.astype(dtype), 1)
        with open(p, "rb") as fh:
            return fh.read()


@functools.lru_cache(maxsize=None)
def dem_seeds() -> dict:
    """``name -> bytes`` of small rasters: float32/int16/float64 GeoTIFFs (plain, tiled, compressed,
    lon/lat, with nodata) and Arc/Info ASCII grids."""
    z = _terrain_z()
    zn = z.copy()
    zn[2, 3] = -9999
    out = {
        "plain.tif": _raster_bytes(z),
        "int16-nodata.tif": _raster_bytes(zn, dtype="int16", nodata=-9999),
        "deflate-tiled.tif": _raster_bytes(_terrain_z(32, 32), compress="deflate", tiled=True,
                                           blockxsize=16, blockysize=16),
        "lonlat.tif": _raster_bytes(z, dtype="float64", crs="EPSG:4326",
                                    transform=(1 / 1200, 0, -84.4, 0, -1 / 1200, 36.7)),
        "nocrs.tif": _raster_bytes(z, crs=None, transform=(1.0, 0.0, 0.0, 0.0, 1.0, 0.0)),
    }
    asc = "ncols 5\nnrows 4\nxllcorner 500000\nyllcorner 4000000\ncellsize 30\nNODATA_value -9999\n"
    asc += "\n".join(" ".join(f"{v:.1f}" for v in row) for row in _terrain_z(4, 5)) + "\n"
    out["grid.asc"] = asc.encode()
    out["nodata.asc"] = asc.replace("104.0", "-9999", 1).encode()
    return out


def _small_map(viz=True, shape=(5, 6), conn=4):
    from terrainnav.graph import grid_graph
    from terrainnav.map import Map
    from terrainnav.terrain import Terrain
    from terrainnav.visibility import Visibility

    z = _terrain_z(*shape)
    z[1, 1] = np.nan
    t = Terrain.from_array(z, height_range=(0, 10), crs="EPSG:32617", transform=UTM, source="fuzz seed")
    g = grid_graph(t, conn)
    vis = None
    if viz:
        vis = Visibility.from_lists(g, [np.arange(i % 4, g.n_edges, 5) for i in range(g.n_nodes)],
                                    meta={"model": "gate", "observer_height": 0.0})
    return Map(t, g, vis, {"connectivity": conn, "cost": "slope"})


def map_bytes(m) -> bytes:
    from terrainnav.map import save_map

    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "m.npz")
        save_map(m, p)
        with open(p, "rb") as fh:
            return fh.read()


@functools.lru_cache(maxsize=None)
def map_seeds() -> dict:
    """``name -> bytes`` of small map archives: a stored visibility matrix, none, and an on-demand
    line-of-sight model (4- and 8-connected)."""
    from terrainnav.map import Map
    from terrainnav.visibility import ModelVisibility, VisibilityModel

    m = _small_map(False, (5, 5), 8)
    model = VisibilityModel("los", observer_height=1.0, max_range=3.0)
    ondemand = Map(m.terrain, m.graph, ModelVisibility(m.terrain, m.graph, model), {"connectivity": 8})
    return {"vis4.npz": map_bytes(_small_map()), "novis8.npz": map_bytes(_small_map(False, (4, 4), 8)),
            "model8.npz": map_bytes(ondemand)}


def npz_arrays(data: bytes) -> dict:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k].copy() for k in z.files}


@functools.lru_cache(maxsize=None)
def seed_map():
    return _small_map()


#: The map file a version 2 scenario seed references (beside it).
SCENARIO_MAP = "m.npz"


def scenario_map_bytes() -> bytes:
    """The bytes of :data:`SCENARIO_MAP`: the map ``map.json`` (version 2) is made on."""
    return map_seeds()["vis4.npz"]


def references_map(name) -> bool:
    """Whether the scenario seed ``name`` is version 2 (needs :data:`SCENARIO_MAP` beside it)."""
    return name == "map.json"


@functools.lru_cache(maxsize=None)
def scenario_seeds() -> dict:
    """``name -> JSON document`` of small scenarios: a grid scenario with every terrain field, a
    graph-only one, and a version 2 one referencing :data:`SCENARIO_MAP` (path and sha256)."""
    import hashlib

    from terrainnav.scenario import Obstacle, Scenario

    m = seed_map()
    g = m.graph
    grid = Scenario(g, m.visibility, 0, g.n_nodes - 1, (Obstacle([3, 4, 5], 0.5, {"kind": "polygon"}),
                                                         Obstacle([10, 11], 0.25)), m.terrain, "grid",
                    {"source": "fuzz"})
    plain = {"format": "terrainnav-scenario", "version": 1, "name": "plain", "n_nodes": 4,
             "edges": [[0, 1, 1.0, 1.5], [1, 2, 2.0, 2.0], [2, 3, 1.0, 1.0], [0, 3, 5.0, 5.0]],
             "visibility": [[1], [2], [], [0]], "start": 0, "goal": 2,
             "obstacles": [{"edges": [1], "p": 0.5}]}
    on_map = {"format": "terrainnav-scenario", "version": 2, "name": "on map",
              "map": {"path": SCENARIO_MAP, "sha256": hashlib.sha256(scenario_map_bytes()).hexdigest()},
              "start": 0, "goal": g.n_nodes - 1, "waypoints": [1, 2],
              "obstacles": [{"edges": [3, 4, 5], "p": 0.5, "meta": {"kind": "oval"}}, {"edges": [10, 11], "p": 0.25}],
              "meta": {"source": "fuzz"}}
    return {"grid.json": json.loads(json.dumps(grid.to_dict())), "plain.json": plain, "map.json": on_map}


@functools.lru_cache(maxsize=None)
def seed_scenario():
    from terrainnav.scenario import Scenario

    return Scenario.from_dict(scenario_seeds()["grid.json"], "seed")


def realization_seeds() -> dict:
    return {"trials.json": [[0], [], [1], [0, 1]]}


def geojson_seeds() -> dict:
    """Obstacle polygons on :func:`seed_map` in rowcol, map x,y and lon/lat positions."""
    sq = [[1.0, 2.0], [1.0, 4.0], [3.5, 4.0], [3.5, 2.0], [1.0, 2.0]]
    x0, y0 = 500000.0, 4000000.0
    xy = [[x0 + 30 * c, y0 - 30 * r] for r, c in sq]
    rowcol = {"type": "FeatureCollection", "coords": "rowcol",
              "features": [{"type": "Feature", "properties": {"p": 0.3, "name": "a"},
                            "geometry": {"type": "Polygon", "coordinates": [sq]}}]}
    mapxy = {"type": "FeatureCollection", "coords": "xy",
             "features": [{"type": "Feature", "properties": {},
                           "geometry": {"type": "MultiPolygon", "coordinates": [[xy]]}}]}
    from terrainnav.georef import to_lonlat

    lon, lat = to_lonlat("EPSG:32617", [p[0] for p in xy], [p[1] for p in xy])
    ll = {"type": "FeatureCollection",
          "features": [{"type": "Feature", "geometry": {"type": "Polygon",
                                                        "coordinates": [[[a, b] for a, b in zip(lon, lat)]]}}]}
    return {"rowcol.geojson": rowcol, "xy.geojson": mapxy, "lonlat.geojson": ll}


def within_seeds() -> dict:
    """``vantage --within`` areas on :func:`seed_map`: the obstacle seeds, a bare Polygon, and
    polygons with a ``crs`` member (the map's CRS, and CRS84) as QGIS writes them."""
    seeds = dict(geojson_seeds())
    sq = seeds["rowcol.geojson"]["features"][0]["geometry"]["coordinates"]
    xy = seeds["xy.geojson"]["features"][0]["geometry"]["coordinates"][0]
    ll = seeds["lonlat.geojson"]["features"][0]["geometry"]["coordinates"]

    def named(ring, name):
        return {"type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": name}},
                "features": [{"type": "Feature", "properties": {}, "geometry": {"type": "Polygon",
                                                                                "coordinates": ring}}]}

    seeds["polygon.geojson"] = {"type": "Polygon", "coords": "rowcol", "coordinates": sq}
    seeds["utm-crs.geojson"] = named(xy, "urn:ogc:def:crs:EPSG::32617")
    seeds["crs84.geojson"] = named(ll, "urn:ogc:def:crs:OGC:1.3:CRS84")
    return seeds
