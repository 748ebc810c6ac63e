"""CLI fuzz targets: each command run in-process (click's CliRunner) in a fresh
folder, on mutated input files and hostile option values.

The promise checked for every run: exit 0 with every requested output present
and valid, and no other file left; or exit 2 with one line ``Error: ...`` of at
most 300 characters naming a file, an option or a value, and the folder
exactly as before (pipes still pipes); never another exit code, a traceback, a
raw warning, C-library chatter on stderr, or a hang.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import stat
import tempfile
import traceback
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

from cli_cases import (build_graph_case, experiment_case, export_scenario_case, info_case, plan_case, preview_case,
                       scenario_case, simulate_case, tune_lambda_case)
from harness import RECORDER, Hang, c_stderr, message_problem, time_limit

#: Inputs per command in the quick profile (``make test``).
QUICK = {"cli-info": 8, "cli-preview": 4, "cli-plan": 12, "cli-simulate": 10, "cli-scenario": 8,
         "cli-build-graph": 8, "cli-export-scenario": 4, "cli-tune-lambda": 2, "cli-experiment": 4,
         "cli-vantage": 8, "cli-layers": 4}
#: Relative share of the ``make fuzz`` cases.
SHARES = {"cli-info": 1, "cli-preview": 0.3, "cli-plan": 1, "cli-simulate": 1, "cli-scenario": 0.7,
          "cli-build-graph": 0.7, "cli-export-scenario": 0.2, "cli-tune-lambda": 0.1, "cli-experiment": 0.2,
          "cli-vantage": 0.5, "cli-layers": 0.3}
SECONDS = 90

# -- running one case -------------------------------------------------------------------
def _listing(d: Path):
    out = {}
    for p in sorted(d.rglob("*")):
        mode = p.lstat().st_mode
        kind = "fifo" if stat.S_ISFIFO(mode) else "dir" if stat.S_ISDIR(mode) else "file"
        out[str(p.relative_to(d))] = (kind, p.stat().st_size if kind == "file" else 0,
                                      p.stat().st_mtime_ns if kind == "file" else 0)
    return out


#: What each command writes, by the option or argument naming the output.
KINDS = {"preview": "image", "plan": None, "simulate": "csv", "scenario": "scenario", "build-graph": "map",
         "export-scenario": "scenario", "tune-lambda": "folder", "experiment": "folder", "vantage": "geojson",
         "layers": "folder"}


def _kind(argv, out):
    cmd = argv[0]
    if cmd == "plan":
        opt = argv[argv.index(out) - 1]
        return {"--preview": "image", "--geojson": "geojson", "--gpx": "gpx"}[opt]
    if cmd == "vantage" and Path(out).name == "coverage.tif":
        return "tif"
    return KINDS[cmd]


#: Names an output of each kind must have (None: any name).
SUFFIXES = {"image": (".png", ".pdf", ".svg"), "geojson": (".geojson", ".json"), "gpx": (".gpx",),
            "map": (".npz",), "scenario": (".json",), "csv": None, "folder": None, "tif": (".tif",)}


def _valid_output(path: Path, kind: str) -> str | None:
    """What is wrong with an output of ``kind`` a successful run wrote, or None."""
    if kind == "folder":
        return None if path.is_dir() and any(path.iterdir()) else f"{path.name}: output folder missing or empty"
    if not path.is_file():
        return f"{path}: requested output missing"
    if SUFFIXES[kind] is not None and path.suffix.lower() not in SUFFIXES[kind]:
        return f"{path.name}: a {kind} written under a name not ending in {'/'.join(SUFFIXES[kind])}"
    data = path.read_bytes()
    suffix = path.suffix.lower()
    try:
        if kind == "image" and suffix == ".png":
            assert data.startswith(b"\x89PNG"), "not a PNG"
        elif kind == "image" and suffix == ".pdf":
            assert data.startswith(b"%PDF"), "not a PDF"
        elif kind in ("gpx",) or (kind == "image" and suffix == ".svg"):
            ET.fromstring(data)
        elif kind == "geojson":
            assert json.loads(data)["type"] == "FeatureCollection"
        elif kind == "scenario":
            from terrainnav.scenario import Scenario

            Scenario.load(path)
        elif kind == "csv":
            rows = list(csv.reader(io.StringIO(data.decode())))
            assert rows and "trial" in rows[0], "no trials header"
        elif kind == "map":
            from terrainnav.map import load_map

            load_map(path)
        elif kind == "tif":
            import rasterio

            with rasterio.open(path) as ds:
                assert ds.count == 1 and ds.read(1).min() >= -1, "not a count raster"
    except Exception as err:  # noqa: BLE001 - reported
        return f"{path.name}: invalid output ({type(err).__name__}: {str(err)[:200]})"
    return None


def _prepare(d: Path, case):
    for name, data in case["files"].items():
        (d / name).write_bytes(data)
    for name, kind in case.get("special", {}).items():
        p = d / name
        if kind == "fifo":
            os.mkfifo(p)
        elif kind == "dir":
            p.mkdir()
        elif kind == "file":
            p.write_text("keep me")


def _runner():
    from click.testing import CliRunner

    try:
        return CliRunner(mix_stderr=False)
    except TypeError:
        return CliRunner()


def run_case(target, case):
    """Run one CLI case and record whatever breaks the promise."""
    from terrainnav.cli.main import cli

    RECORDER.count(target)
    argv = case["argv"]
    with tempfile.TemporaryDirectory(prefix="tnfuzz-cli-") as tmp:
        d = Path(tmp)
        _prepare(d, case)
        before = _listing(d)
        problem = None
        with contextlib.chdir(d), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                with c_stderr() as noise, time_limit(SECONDS):
                    r = _runner().invoke(cli, argv, catch_exceptions=True)
            except Hang as err:
                r, problem = None, f"hang: {err}"
        if r is not None:
            problem = _judge(d, case, r, before, noise[0] if noise else "", caught)
        if r is not None and r.exit_code == 0 and not problem:
            RECORDER.accepted[target] = RECORDER.accepted.get(target, 0) + 1
        if problem:
            files = dict(case["files"])
            RECORDER.finding(target, f"{_show(argv)}: {problem}", files,
                             {"argv": argv, "special": case.get("special", {}), "outputs": case["outputs"],
                              "expect_fail": case.get("expect_fail", False)})


def _show(argv):
    return "terrainnav " + " ".join(repr(a) if (" " in a or not a) else a for a in argv)[:300]


def _judge(d, case, r, before, noise, caught):
    err = r.stderr if hasattr(r, "stderr") else ""
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        tb = "".join(traceback.format_exception(r.exception)[-3:])
        return f"exception {type(r.exception).__name__}: {str(r.exception)[:200]}\n{tb}"
    if noise.strip():
        return f"C library wrote to stderr: {noise.strip()[:200]!r}"
    raw = [w for w in caught if not w.category.__module__.startswith("terrainnav")
           and not issubclass(w.category, ResourceWarning)]
    if raw:
        return f"raw warning {raw[0].category.__name__}: {str(raw[0].message)[:200]}"
    after = _listing(d)
    for name, kind in case.get("special", {}).items():
        now = after.get(name, ("gone",))[0]
        if now != kind:
            return f"special output {name} ({kind}) was replaced or removed: now {now}"
        if kind == "file" and r.exit_code != 0 and after.get(name) != before.get(name):
            return f"existing file {name} was changed by a failing run"
    if r.exit_code == 2:
        lines = [ln for ln in err.strip().splitlines() if ln.strip()]
        names = [a for a in case["argv"][1:] if len(a.strip()) >= 2] + list(case["files"])
        names += [repr(a) for a in case["argv"][1:]] + [f"{a}:" for a in case["argv"][1:] if a]
        names += [repr(part) for a in case["argv"][1:] if "," in a for part in a.split(",")]  # one of a list
        if not lines:
            return "exit 2 with nothing on stderr"
        bad = message_problem("\n".join(lines), names if lines[-1].startswith("Error:") else ())
        if bad is None and not lines[-1].startswith("Error:"):
            bad = f"stderr does not end with an Error line: {lines[-1][:200]!r}"
        if bad:
            return bad
        if after != before:
            new = sorted(set(after) - set(before)) or sorted(k for k in after if after[k] != before.get(k))
            return f"exit 2 but the folder changed: {new[:5]}"
        return None
    if r.exit_code != 0:
        return f"exit code {r.exit_code} (stderr {err.strip()[-200:]!r})"
    if case.get("expect_fail"):
        return "a run with an invalid option value succeeded"
    if "Traceback" in err:
        return "traceback on stderr"
    for out in case["outputs"]:
        bad = _valid_output(d / out, _kind(case["argv"], out))
        if bad:
            return bad
    expected = set(before) | set(case["outputs"])
    extra = [k for k in after if k not in expected and not any(k.startswith(o + os.sep) for o in case["outputs"])]
    if extra:
        return f"left unexpected files: {extra[:5]}"
    if "--json" in case["argv"]:
        try:
            json.loads(r.stdout)
        except ValueError:
            return "--json printed something that is not JSON"
    return None


def _target(name, strategy):
    return (lambda: strategy().map(lambda case: (case,)), lambda case: run_case(name, case))


CLI_TARGETS = {name: _target(name, strategy) for name, strategy in [
    ("cli-info", info_case), ("cli-preview", preview_case), ("cli-plan", plan_case),
    ("cli-simulate", simulate_case), ("cli-scenario", scenario_case), ("cli-build-graph", build_graph_case),
    ("cli-export-scenario", export_scenario_case), ("cli-tune-lambda", tune_lambda_case),
    ("cli-experiment", experiment_case)]}

from cli_gis import GIS_CASES  # noqa: E402 - vantage and layers, in their own module (they use the helpers above)

CLI_TARGETS.update({name: _target(name, strategy) for name, strategy in GIS_CASES})


def replay_cli(target, case_dir: Path, meta: dict):
    files = {f.name: f.read_bytes() for f in case_dir.iterdir() if f.name != "case.json"}
    case = {"argv": meta["argv"], "files": files, "outputs": meta.get("outputs", []),
            "special": meta.get("special", {}), "expect_fail": meta.get("expect_fail", False)}
    run_case(target, case)

