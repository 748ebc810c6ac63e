"""Fuzz targets: one Hypothesis property per loader (and, in ``cli_targets``, per command).

Each target draws a hostile input from :mod:`strategies`, writes it to a
fresh folder, runs the loader under :func:`harness.check_library_call` and,
when the input is accepted, checks the result is usable (and, for a share of
accepted maps and scenarios, runs compiled kernels on it in the crash worker).
``replay(target, case_dir, meta)`` re-runs a kept input.
"""

from __future__ import annotations

import copy
import json
import shutil
import tempfile
from pathlib import Path

from hypothesis import strategies as st

import corpus
import strategies as S
from harness import RECORDER, WORKER, check_library_call

#: Share of accepted maps/scenarios whose kernels run in the crash worker
#: (every one when 1); set by the profile.
CRASH_EVERY = {"value": 4}
_accepted = {"n": 0}


def _crash_check(target, kind, path, files, meta):
    _accepted["n"] += 1
    if CRASH_EVERY["value"] and _accepted["n"] % CRASH_EVERY["value"] == 0:
        problem = WORKER.run(kind, path)
        if problem:
            RECORDER.finding(target, problem, files, meta)


class _Folder:
    def __enter__(self):
        self.path = Path(tempfile.mkdtemp(prefix="tnfuzz-"))
        return self.path

    def __exit__(self, *exc):
        shutil.rmtree(self.path, ignore_errors=True)


# -- DEM ------------------------------------------------------------------------
LOAD_KW = [{}, {"size": 3}, {"size": (2, 3)}, {"height_range": None}, {"resampling": "nearest", "size": 4},
           {"window": ((0, 3), (1, 4))}, {"band": 2}]


@st.composite
def dem_inputs(draw):
    seeds = corpus.dem_seeds()
    name = draw(st.sampled_from(sorted(seeds)))
    data = seeds[name]
    data = draw(S.mutated_text(data) if name.endswith(".asc") and draw(st.booleans()) else S.mutated_bytes(data))
    return name, data, draw(st.sampled_from(range(len(LOAD_KW))))


def check_dem(name, data, kw_index):
    from terrainnav.dem import load_dem
    from terrainnav.errors import BudgetExceeded, InvalidDEMError
    from terrainnav.graph import grid_graph

    kw = LOAD_KW[kw_index]
    meta = {"name": name, "kw": kw_index}
    with _Folder() as d:
        p = d / name
        p.write_bytes(data)
        ok, t = check_library_call("dem", lambda: load_dem(p, **kw), (InvalidDEMError, BudgetExceeded),
                                   [p], {name: data}, meta)
        if ok:
            check_library_call("dem", lambda: grid_graph(t, 8), (), [], {name: data}, meta, count=False)


# -- map archives ------------------------------------------------------------------
@st.composite
def map_inputs(draw):
    seeds = corpus.map_seeds()
    name = draw(st.sampled_from(sorted(seeds)))
    if draw(st.integers(0, 3)) == 0:
        return name, draw(S.mutated_bytes(seeds[name]))
    return name, draw(S.mutated_arrays(corpus.npz_arrays(seeds[name])))


def check_map(name, data):
    from terrainnav.errors import BudgetExceeded, InvalidMapError
    from terrainnav.map import load_map

    with _Folder() as d:
        p = d / "m.npz"
        p.write_bytes(data)
        ok, m = check_library_call("map", lambda: load_map(p), (InvalidMapError, BudgetExceeded), [p],
                                   {"m.npz": data}, {"name": name})
        if ok:
            _crash_check("map", "map", p, {"m.npz": data}, {"name": name})


# -- scenario JSON -----------------------------------------------------------------
@st.composite
def json_inputs(draw, seeds):
    name = draw(st.sampled_from(sorted(seeds)))
    doc, edit = draw(S.mutated_json(seeds[name]))
    cut = draw(st.integers(0, 1000))
    return name, S.dump_json(doc, edit, lambda n: min(cut, n))


#: Hostile values of a version 2 scenario's ``map`` fields (paths are read from its folder).
MAP_PATHS = ["../m.npz", ".", "/", "m.npz/", "missing.npz", "s.json", "/dev/zero", "~/m.npz", "M.NPZ", " m.npz"]


def _sha_variants(sha):
    return ["0" * 64, sha.upper(), sha[:63], sha + "0", "g" * 64, sha[::-1]]


@st.composite
def hostile_waypoints(draw, doc):
    """A ``waypoints`` value for the scenario document ``doc``: valid tours, and lists that are
    huge, negative, non-integer, nested, or hold a waypoint equal to its neighbour."""
    start, goal = doc.get("start", 0), doc.get("goal", 1)
    small = st.integers(0, 12)
    kind = draw(st.sampled_from(["valid", "huge", "long", "negative", "non-int", "nested", "start", "goal",
                                 "repeat", "not a list"]))
    if kind == "valid":
        return draw(st.lists(small, max_size=5))        # refused when it repeats a neighbour or leaves the graph
    if kind == "huge":
        return [draw(st.sampled_from([2**31, 2**63, 2**64, 10**400]))]
    if kind == "long":
        return draw(st.sampled_from([[1, 2] * 500, [1, 2] * 500 + [1], list(range(3)) * 4000]))
    if kind == "negative":
        return [draw(st.integers(-2**63, -1))]
    if kind == "non-int":
        return [draw(st.sampled_from([1.5, 1.0, "1", None, True, float("nan"), {}]))]
    if kind == "nested":
        return [[draw(small)]]
    if kind == "start":
        return [start, *draw(st.lists(small, max_size=2))]
    if kind == "goal":
        return [*draw(st.lists(small, max_size=2)), goal]
    if kind == "repeat":
        v = draw(small)
        return [v, v]
    return draw(st.sampled_from(["1,2", 3, {"0": 1}]))


@st.composite
def scenario_inputs(draw):
    """``(seed name, JSON bytes, bytes of the map beside it or None)``.  A version 2 seed's
    map is the seed map, a mutated one (its sha256 recorded in the scenario, or not), or
    none; its ``map`` fields are sometimes replaced by hostile paths and digests.  Any
    seed's ``waypoints`` are sometimes replaced by :func:`hostile_waypoints`."""
    import hashlib

    seeds = corpus.scenario_seeds()
    name = draw(st.sampled_from(sorted(seeds)))
    doc, mapdata = seeds[name], None
    if corpus.references_map(name):
        mapdata = corpus.scenario_map_bytes()
        kind = draw(st.sampled_from(["seed", "seed", "mutated", "mutated+sha", "absent"]))
        if kind.startswith("mutated"):
            mapdata = draw(S.mutated_arrays(corpus.npz_arrays(mapdata), 2))
        if kind == "mutated+sha":
            doc = copy.deepcopy(doc)
            doc["map"]["sha256"] = hashlib.sha256(mapdata).hexdigest()
        if kind == "absent":
            mapdata = None
        if draw(st.integers(0, 3)) == 0:
            doc = copy.deepcopy(doc)
            field = draw(st.sampled_from(["path", "sha256"]))
            pool = MAP_PATHS if field == "path" else _sha_variants(doc["map"]["sha256"])
            doc["map"][field] = draw(st.sampled_from(pool))
    if draw(st.integers(0, 2)) == 0:
        doc = {**copy.deepcopy(doc), "waypoints": draw(hostile_waypoints(doc))}
    doc, edit = draw(S.mutated_json(doc))
    cut = draw(st.integers(0, 1000))
    return name, S.dump_json(doc, edit, lambda n: min(cut, n)), mapdata


def check_scenario(name, data, mapdata=None):
    from terrainnav.errors import BudgetExceeded, InvalidScenarioError
    from terrainnav.scenario import Scenario

    files = {"s.json": data, **({corpus.SCENARIO_MAP: mapdata} if mapdata is not None else {})}
    with _Folder() as d:
        p = d / "s.json"
        p.write_bytes(data)
        if mapdata is not None:
            (d / corpus.SCENARIO_MAP).write_bytes(mapdata)
        ok, s = check_library_call("scenario", lambda: Scenario.load(p), (InvalidScenarioError, BudgetExceeded),
                                   [p], files, {"name": name})
        if ok:
            def use():
                back = Scenario.from_dict(json.loads(json.dumps(s.to_dict())), "round trip")
                assert back.graph.n_edges == s.graph.n_edges
                assert back.waypoints == s.waypoints and back.map_ref == s.map_ref
                stops = s.stops
                assert all(a != b for a, b in zip(stops[:-1], stops[1:]))
                s.uncertain_mask()
                fly_tour(s)
            check_library_call("scenario", use, (), [], files, {"name": name, "stage": "use"}, count=False)
            _crash_check("scenario", "scenario", p, files, {"name": name})


def fly_tour(s):
    """The SP agent over an accepted scenario's waypoints, nothing blocked: a status, never a crash."""
    import numpy as np

    from terrainnav.mission import run_mission
    from terrainnav.planning.agents import ShortestPathAgent

    m = run_mission(s, (), ShortestPathAgent(), np.random.default_rng(0), max_steps=400)
    steps = m.waypoint_steps
    assert [int(m.path[i]) for i in steps] == list(s.waypoints[:len(steps)])
    assert m.reached == (m.status == "reached") and (not m.connected or m.reached or m.status == "step-limit")


# -- realisations and obstacle polygons ----------------------------------------------
def realization_inputs():
    return json_inputs(corpus.realization_seeds())


def check_realizations(name, data):
    from terrainnav.errors import BudgetExceeded, InvalidScenarioError
    from terrainnav.simulate import load_realizations

    s = corpus.seed_scenario()
    with _Folder() as d:
        p = d / "r.json"
        p.write_bytes(data)
        ok, reals = check_library_call("realizations", lambda: load_realizations(p, s),
                                       (InvalidScenarioError, BudgetExceeded), [p], {"r.json": data}, {"name": name})
        if ok:
            check_library_call("realizations", lambda: [s.blocked_mask(r) for r in reals], (), [],
                               {"r.json": data}, {"name": name, "stage": "use"}, count=False)


def geojson_inputs():
    return json_inputs(corpus.geojson_seeds())


def check_geojson(name, data):
    from terrainnav.errors import BudgetExceeded, InvalidParameterError, InvalidScenarioError, NodeNotFound
    from terrainnav.sources import scenario_from_map

    m = corpus.seed_map()
    with _Folder() as d:
        p = d / "o.geojson"
        p.write_bytes(data)
        check_library_call("geojson", lambda: scenario_from_map(m, "0,0", "4,5", polygons=p),
                           (InvalidScenarioError, InvalidParameterError, NodeNotFound, BudgetExceeded), [p],
                           {"o.geojson": data}, {"name": name})


def within_inputs():
    return json_inputs(corpus.within_seeds())


def check_within(name, data):
    """The ``vantage --within`` loader: read the file, then the nodes inside its polygons; an
    accepted area must be a mask of the map's nodes that the greedy cover can be restricted to."""
    import numpy as np

    from terrainnav._io import read_json
    from terrainnav.errors import InvalidParameterError
    from terrainnav.map import Map
    from terrainnav.vantage_cover import greedy_cover, within_mask
    from terrainnav.visibility import VisibilityModel

    m = corpus.seed_map()
    with _Folder() as d:
        p = d / "area.geojson"
        p.write_bytes(data)
        ok, mask = check_library_call(
            "within", lambda: within_mask(m.terrain, m.graph, read_json(p, "--within", InvalidParameterError),
                                          src=p.name), (InvalidParameterError,), [p.name], {"area.geojson": data},
            {"name": name})
        if ok:
            def use():
                assert mask.dtype == bool and mask.shape == (m.graph.n_nodes,) and mask.any()
                vm = Map(m.terrain, m.graph, visibility_model=VisibilityModel("gate", max_range=2))
                c = greedy_cover(vm, 1, within=mask)
                assert mask[c.nodes[0]]

            check_library_call("within", use, (), [], {"area.geojson": data}, {"name": name, "stage": "use"},
                               count=False)


# -- bounding boxes and the DEM API's answers --------------------------------------------
BBOX_SEEDS = [b"-84.399,36.696,-84.395,36.699", b"-84.3,36.5,-84.2,36.6", b"-180,-90,180,90", b"0,0,1e-9,1e-9",
              b"-84.395,36.699,-84.399,36.696", b"1e308,0,1e309,1", b" -84.4 , 36.69 ,-84.39,36.7 "]
#: A box inside the ``lonlat.tif`` seed raster.
SEED_BOX = (-84.399, 36.696, -84.395, 36.699)
RESPONSE_TYPES = ["application/octet-stream", "image/tiff", "text/html; charset=utf-8", "", "text/plain"]


@st.composite
def bbox_inputs(draw):
    text = draw(S.mutated_text(draw(st.sampled_from(BBOX_SEEDS)), 3))
    return text, draw(st.sampled_from(["COP30", "srtmgl3", "GEDI_L3", "nope"]))


def check_bbox(text, dem):
    """A box string as the commands split it: refused in one line, or read from the lon/lat seed raster."""
    from terrainnav.errors import BudgetExceeded, InvalidDEMError, InvalidParameterError
    from terrainnav.fetch import check_request
    from terrainnav.regrid import load_dem_metric

    parts = text.decode("latin-1").split(",")
    files, meta = {"bbox.txt": text}, {"dem": dem}
    check_library_call("bbox", lambda: check_request(dem, parts), (InvalidParameterError,), [], files, meta)
    with _Folder() as d:
        p = d / "lonlat.tif"
        p.write_bytes(corpus.dem_seeds()["lonlat.tif"])
        check_library_call("bbox", lambda: load_dem_metric(p, bbox=parts),
                           (InvalidParameterError, InvalidDEMError, BudgetExceeded), [p], files, meta, count=False)


@st.composite
def response_inputs(draw):
    kind = draw(st.sampled_from(["raster", "raster", "page"]))
    if kind == "raster":
        name = draw(st.sampled_from(["lonlat.tif", "plain.tif", "deflate-tiled.tif"]))
        data = draw(S.mutated_bytes(corpus.dem_seeds()[name], 4))
    else:
        data = draw(S.mutated_text(b"<!DOCTYPE html><html><head><title>Error</title></head><body><p>Error: "
                                   b"Invalid API key &amp; more</p><script>x()</script></body></html>", 3))
    return data, draw(st.sampled_from(range(len(RESPONSE_TYPES))))


def check_response(data, type_index):
    """Whatever a server sends as the DEM of ``SEED_BOX`` is a checked raster or one DownloadError line."""
    from terrainnav.errors import DownloadError
    from terrainnav.fetch import check_raster

    with _Folder() as d:
        p = d / "answer.tif"
        p.write_bytes(data)
        check_library_call("dem-response", lambda: check_raster(p, SEED_BOX, RESPONSE_TYPES[type_index]),
                           (DownloadError,), [], {"answer.tif": data}, {"type": type_index})


#: target name -> (strategy factory, check taking the drawn tuple's items)
LIBRARY_TARGETS = {
    "dem": (dem_inputs, check_dem),
    "map": (map_inputs, check_map),
    "scenario": (scenario_inputs, check_scenario),
    "realizations": (realization_inputs, check_realizations),
    "geojson": (geojson_inputs, check_geojson),
    "within": (within_inputs, check_within),
    "bbox": (bbox_inputs, check_bbox),
    "dem-response": (response_inputs, check_response),
}


def replay(target, case_dir: Path, meta: dict):
    """Run a kept input of ``target`` again."""
    files = {f.name: f.read_bytes() for f in case_dir.iterdir() if f.name != "case.json"}
    (name, data), = files.items() if len(files) == 1 else [(None, None)]
    if target == "dem":
        check_dem(meta["name"], data, meta.get("kw", 0))
    elif target == "map":
        check_map(meta.get("name", "m.npz"), data)
    elif target == "scenario":
        check_scenario(meta.get("name", "s.json"), files["s.json"], files.get(corpus.SCENARIO_MAP))
    elif target == "bbox":
        check_bbox(files["bbox.txt"], meta["dem"])
    elif target == "dem-response":
        check_response(files["answer.tif"], meta.get("type", 0))
    elif target in ("realizations", "geojson", "within"):
        LIBRARY_TARGETS[target][1](meta.get("name", name), data)
    else:
        from cli_targets import replay_cli

        replay_cli(target, case_dir, meta)
