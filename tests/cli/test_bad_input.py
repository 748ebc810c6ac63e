"""The bad-input promise of every command: exit code 2, one line naming the file or value, no traceback, no file left.

Each command meets each kind of bad input it can take: a missing input file,
a corrupt one, a bad number, and a point off the map.  A kind a command
cannot take (``experiment`` reads no file, ``build-graph`` takes no point) is
not in the table; ``fetch-dem`` reads no file, so its "missing file" is a missing output folder.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from .clitools import assert_error, listing, run

#: Thirteen waypoints on the 10 x 10 test map: one more than the exact order solver takes.
MANY_VIA = [a for r in range(1, 8) for c in (1, 7) if (r, c) != (7, 7) for a in ("--via", f"{r},{c}")]

#: command -> kind -> (arguments, what the error line must name).  ``{map}``, ``{scenario}``,
#: ``{dem}`` are good inputs; ``{missing}`` a path that does not exist; ``{junk_npz}``,
#: ``{junk_json}``, ``{junk_tif}`` files of garbage; ``{out}`` the output (a file or folder).
CASES = {
    "build-graph": {
        "missing file": (["{missing}.tif", "-o", "{out}.npz"], "{missing}.tif"),
        "corrupt file": (["{junk_tif}", "-o", "{out}.npz"], "{junk_tif}"),
        "bad number": (["{dem}", "-o", "{out}.npz", "--max-range", "nan"], "--max-range"),
    },
    "fetch-dem": {
        "missing file": (["--bbox", "-84.3,36.5,-84.2,36.6", "-o", "{missing}/area.tif"], "{missing}"),
        "bad number": (["--bbox", "-84.3,36.5,-84.2,36.6", "-o", "{out}.tif", "--timeout", "0"], "--timeout"),
        "off-map point": (["--bbox", "-190,36.5,-84.2,36.6", "-o", "{out}.tif"], "within -180..180"),
    },
    "info": {
        "missing file": (["{missing}.npz"], "{missing}.npz"),
        "corrupt file": (["{junk_npz}"], "{junk_npz}"),
        "bad number": (["{map}", "--looking", "--p-estimate", "1.5"], "--p-estimate"),
        "off-map point": (["{map}", "--looking", "--no-tune", "--start", "0,99"], "--start '0,99'"),
    },
    "plan": {
        "missing file": (["{missing}.npz", "--start", "0,9", "--goal", "9,0", "--gpx", "{out}.gpx"], "{missing}.npz"),
        "corrupt file": (["{junk_json}", "--gpx", "{out}.gpx"], "{junk_json}"),
        "bad number": (["{map}", "--start", "0,9", "--goal", "9,0", "--lambda", "-2", "--preview", "{out}.png"],
                       "--lambda"),
        "off-map point": (["{map}", "--start", "0,9", "--goal", "90,0", "--preview", "{out}.png",
                           "--geojson", "{out}.geojson"], "--goal '90,0'"),
        "off-map waypoint": (["{map}", "--start", "0,9", "--goal", "9,0", "--via", "2,2", "--via", "0,99",
                              "--gpx", "{out}.gpx"], "--via '0,99' (row 0, col 99) is off the map"),
        "nodata waypoint": (["{map}", "--start", "0,9", "--goal", "9,0", "--via", "4,4", "--preview", "{out}.png"],
                            "--via '4,4' (row 4, col 4) is a cell without data"),
        "repeated waypoint": (["{map}", "--start", "0,9", "--goal", "9,0", "--via", "3,3", "--via", "3,3",
                               "--kml", "{out}.kml"], "--via '3,3' names the same node as --via '3,3'"),
        "too many waypoints": (["{map}", "--start", "0,9", "--goal", "9,0", *MANY_VIA, "--order", "best",
                                "--gpx", "{out}.gpx"], "--order best: 13 waypoints"),
    },
    "preview": {
        "missing file": (["{missing}.npz", "-o", "{out}.png"], "{missing}.npz"),
        "corrupt file": (["{junk_npz}", "-o", "{out}.png"], "{junk_npz}"),
        "bad number": (["{map}", "-o", "{out}.png", "--top", "0"], "--top"),
        "off-map point": (["{map}", "-o", "{out}.png", "--looking", "--no-tune", "--xy", "--start", "1,1"],
                          "--start '1,1' is off the map"),
    },
    "layers": {
        "missing file": (["{missing}.npz", "-o", "{out}"], "{missing}.npz"),
        "corrupt file": (["{junk_npz}", "-o", "{out}"], "{junk_npz}"),
        "bad number": (["{map}", "-o", "{out}", "--memory-limit", "-1"], "--memory-limit"),
        "over the memory limit": (["{vis_map}", "-o", "{out}", "--memory-limit", "6K", "--no-progress"],
                                  "a total viewshed of 10x10 cells"),
        "output is a file": (["{vis_map}", "-o", "{junk_json}", "--no-progress"], "{junk_json}"),
    },
    "scenario": {
        "missing file": (["{missing}.npz", "--start", "0,9", "--goal", "9,0", "--auto-obstacles", "1",
                          "-o", "{out}.json"], "{missing}.npz"),
        "corrupt file": (["{map}", "--start", "0,9", "--goal", "9,0", "--obstacles", "{junk_json}",
                          "-o", "{out}.json"], "{junk_json}"),
        "bad number": (["{map}", "--start", "0,9", "--goal", "9,0", "--auto-obstacles", "1", "--radii", "0,1",
                        "-o", "{out}.json"], "--radii"),
        "off-map point": (["{map}", "--start", "-1,9", "--goal", "9,0", "--auto-obstacles", "1",
                           "-o", "{out}.json"], "--start '-1,9'"),
        "off-map waypoint": (["{map}", "--start", "top-right", "--goal", "bottom-left", "--lonlat", "--via", "10,10",
                              "--auto-obstacles", "1", "-o", "{out}.json"], "--via '10,10'"),
        "nodata waypoint": (["{map}", "--start", "0,9", "--goal", "9,0", "--via", "4,4", "--auto-obstacles", "1",
                             "-o", "{out}.json"], "--via '4,4' (row 4, col 4) is a cell without data"),
        "repeated waypoint": (["{map}", "--start", "0,9", "--goal", "9,0", "--via", "0,9", "--auto-obstacles", "1",
                               "-o", "{out}.json"], "--via '0,9' names the same node as --start"),
        "too many waypoints": (["{map}", "--start", "0,9", "--goal", "9,0", *MANY_VIA, "--order", "best",
                                "--auto-obstacles", "1", "-o", "{out}.json"], "use --order best-2opt"),
    },
    "export-scenario": {
        "missing file": (["terrain", "--dem", "{missing}.tif", "-o", "{out}.json"], "{missing}.tif"),
        "corrupt file": (["terrain", "--dem", "{junk_tif}", "-o", "{out}.json"], "{junk_tif}"),
        "bad number": (["plateau", "--p", "nan", "-o", "{out}.json"], "--p"),
        "off-map point": (["terrain", "--dem", "{dem}", "--size", "8", "--obstacle", "500,500,2,2",
                           "-o", "{out}.json"], "holds no edge"),
    },
    "simulate": {
        "missing file": (["{missing}.json", "--trials", "2", "--out", "{out}.csv"], "{missing}.json"),
        "corrupt file": (["{junk_json}", "--trials", "2", "--out", "{out}.csv"], "{junk_json}"),
        "bad number": (["{scenario}", "--trials", "2", "--max-steps", "0", "--out", "{out}.csv"], "--max-steps"),
        "off-map point": (["{scenario}", "--realizations", "{reals}", "--out", "{out}.csv"], "reals.json"),
    },
    "experiment": {
        "bad number": (["plateau", "--quick", "--trials", "-1", "--out", "{out}"], "--trials"),
    },
    "tune-lambda": {
        "missing file": (["{missing}.json", "--out", "{out}"], "{missing}.json"),
        "corrupt file": (["{junk_npz}", "--out", "{out}"], "{junk_npz}"),
        "bad number": (["{scenario}", "--min-trials", "1", "--out", "{out}"], "--min-trials"),
        "off-map point": (["{map}", "--start", "0,9", "--goal", "9,99", "--out", "{out}"], "--goal '9,99'"),
    },
    "vantage": {
        "missing file": (["{missing}.npz", "-o", "{out}.geojson"], "{missing}.npz"),
        "corrupt file": (["{map}", "--within", "{junk_json}", "-o", "{out}.geojson"], "{junk_json}"),
        "bad number": (["{map}", "--top", "0", "-o", "{out}.geojson"], "--top"),
        "off-map point": (["{map}", "--within", "{far_area}", "-o", "{out}.geojson"], "holds no node"),
        "no visibility model": (["{map}", "-o", "{out}.geojson"], "no visibility model"),
        "too many points": (["{vis_map}", "--top", "100", "-o", "{out}.geojson"], "99 nodes of the map"),
        "too many points in the area": (["{vis_map}", "--top", "5", "--within", "{small_area}", "-o", "{out}.geojson"],
                                        "4 nodes of the map inside the --within area"),
        "bad separation": (["{vis_map}", "--min-separation", "-30", "-o", "{out}.geojson"], "--min-separation"),
        "empty file": (["{vis_map}", "--within", "{empty}", "-o", "{out}.geojson"], "{empty}"),
        "hostile area": (["{vis_map}", "--within", "{hostile_area}", "-o", "{out}.geojson"],
                         "ring that is not >= 3 finite positions"),
        "missing output folder": (["{vis_map}", "-o", "{missing}/points.geojson"], "{missing}"),
        "bad output name": (["{vis_map}", "-o", "{out}.tif"], "name the file .geojson or .json"),
        "over the memory limit": (["{vis_map}", "-o", "{out}.geojson", "--memory-limit", "6K", "--no-progress"],
                                  "a total viewshed of 10x10 cells"),
    },
}

TABLE = [(cmd, kind) for cmd, kinds in CASES.items() for kind in kinds]


@pytest.fixture
def vis_map_file(tmp_path, map_file):
    """``map_file`` (99 nodes) with a ``los`` visibility model and no stored visibility."""
    from terrainnav.map import Map, load_map, save_map
    from terrainnav.visibility import VisibilityModel

    m = load_map(map_file)
    p = tmp_path / "vis.npz"
    save_map(Map(m.terrain, m.graph, visibility_model=VisibilityModel("los", observer_height=2.0, max_range=3)), p)
    return p


@pytest.fixture
def inputs(tmp_path, map_file, vis_map_file, scenario_file, dem):
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    (tmp_path / "junk.json").write_text('{"format": "terrainnav-scenario", "edges": [[0, 1, ')
    (tmp_path / "junk.tif").write_bytes(b"II*\x00" + b"\xff" * 300)
    (tmp_path / "reals.json").write_text(json.dumps([[0], [99]]))  # obstacle 99 does not exist
    (tmp_path / "far.geojson").write_text(json.dumps({"type": "Polygon", "coords": "rowcol",
                                                      "coordinates": [[[500, 500], [500, 510], [510, 500], [500, 500]]]}))
    (tmp_path / "small.geojson").write_text(json.dumps({"type": "Polygon", "coords": "rowcol",
                                                        "coordinates": [[[0, 0], [0, 2], [2, 2], [2, 0], [0, 0]]]}))
    (tmp_path / "hostile.geojson").write_text(json.dumps({"type": "Feature", "coords": "rowcol", "geometry": {
        "type": "Polygon", "coordinates": [[[0, 0], [0, float("nan")], [1e308, "1"]]]}}))
    (tmp_path / "empty.geojson").write_bytes(b"")
    return {"map": map_file, "vis_map": vis_map_file, "scenario": scenario_file, "dem": dem,
            "missing": tmp_path / "nothing", "small_area": tmp_path / "small.geojson",
            "hostile_area": tmp_path / "hostile.geojson", "empty": tmp_path / "empty.geojson",
            "junk_npz": tmp_path / "junk.npz", "junk_json": tmp_path / "junk.json",
            "junk_tif": tmp_path / "junk.tif", "reals": tmp_path / "reals.json", "far_area": tmp_path / "far.geojson", "out": tmp_path / "result"}


@pytest.mark.parametrize("command, kind", TABLE, ids=[f"{c}-{k.replace(' ', '-')}" for c, k in TABLE])
def test_bad_input(command, kind, inputs, tmp_path, monkeypatch):
    from terrainnav import _validation

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(_validation, "_memory_limit", None)  # a --memory-limit run in this process is undone after
    args, names = CASES[command][kind]
    args = [a.format(**inputs) for a in args]
    before = listing(tmp_path)
    r = run(command, *args)
    assert_error(r, names.format(**inputs), folder=tmp_path, before=before)


def test_every_command_is_in_the_table():
    from terrainnav.cli.main import COMMANDS

    assert set(CASES) == set(COMMANDS)
    assert all(len(kinds) >= 3 for cmd, kinds in CASES.items() if cmd != "experiment")
    assert np.all([k in ("missing file", "corrupt file", "empty file", "bad number", "bad separation", "off-map point",
                         "off-map waypoint", "nodata waypoint", "repeated waypoint", "too many waypoints",
                         "no visibility model", "too many points", "too many points in the area", "hostile area",
                         "missing output folder", "output is a file", "bad output name", "over the memory limit")
                   for kinds in CASES.values() for k in kinds])
    assert len(MANY_VIA) == 26
