"""CLI fuzz cases: for each command a Hypothesis strategy drawing its argv, its input files
(seed files, mutated or not) and the outputs it should write; a third of the draws are
"clean", runs that should succeed.  :mod:`cli_targets` runs and judges them."""

from __future__ import annotations

from hypothesis import strategies as st

import corpus
import strategies as S

HOSTILE = ["", "-1", "0", "1", "2", "3", "99999999999999999999", "1e308", "nan", "inf", "-inf", "abc", "1,2",
           "0,0", "-1,-1", "4,5", "top-left", "bottom-right", "centre", "node:0", "node:3",
           "node:99999999999999999999", "\u00e9", " ", "auto", "none", "0.5", "1e-320", "-0", "a\x00b"]


# -- input files ----------------------------------------------------------------------
@st.composite
def _file(draw, kind, clean=False):
    """``(name, bytes)`` of an input file of ``kind``, mutated a third of the time (never when ``clean``)."""
    mutate = not clean and draw(st.integers(0, 2)) == 0
    if kind == "map":
        seeds = corpus.map_seeds()
        name = draw(st.sampled_from(sorted(seeds)))
        data = seeds[name]
        if mutate:
            data = draw(S.mutated_arrays(corpus.npz_arrays(data), 2))
        return "m.npz", data
    if kind == "dem":
        seeds = corpus.dem_seeds()
        name = draw(st.sampled_from(sorted(seeds)))
        data = seeds[name]
        return name, draw(S.mutated_bytes(data, 3)) if mutate else data
    seeds = {"scenario": corpus.scenario_seeds, "realizations": corpus.realization_seeds,
             "geojson": corpus.geojson_seeds, "within": corpus.within_seeds}[kind]()
    name = draw(st.sampled_from(sorted(seeds)))
    doc, edit = draw(S.mutated_json(seeds[name], 2)) if mutate else (seeds[name], None)
    fname = {"scenario": "s.json", "realizations": "r.json", "geojson": "o.geojson", "within": "area.geojson"}[kind]
    return fname, S.dump_json(doc, edit, lambda n: n // 2)


@st.composite
def _scenario_files(draw, clean=False):
    """``(name, files)``: a scenario file, and beside it the map a version 2 one references
    (the seed map; a third of the time, unless ``clean``, a mutated map or none)."""
    name, data = draw(_file("scenario", clean))
    files = {name: data}
    if b'"version": 2' in data or b'"map"' in data:
        kind = "seed" if clean else draw(st.sampled_from(["seed", "seed", "seed", "mutated", "absent"]))
        if kind == "seed":
            files[corpus.SCENARIO_MAP] = corpus.scenario_map_bytes()
        elif kind == "mutated":
            files[corpus.SCENARIO_MAP] = draw(S.mutated_arrays(corpus.npz_arrays(corpus.scenario_map_bytes()), 2))
    return name, files


@st.composite
def _value(draw, valid, clean=False):
    """A valid value most of the time (always when ``clean``), else a hostile one."""
    if not clean and draw(st.integers(0, 5)) == 0:
        return draw(st.sampled_from(HOSTILE))
    return draw(st.sampled_from(valid))


@st.composite
def _options(draw, pool, clean=False):
    """``argv`` pieces for a random subset of ``pool`` (option -> valid values, or None for a flag)."""
    out = []
    for opt in sorted(pool):
        if draw(st.integers(0, 2)):
            continue
        valid = pool[opt]
        if valid is None:
            out.append(opt)
        else:
            out += [opt, draw(_value(valid, clean))]
    return out


@st.composite
def _output(draw, name, alternatives=(), clean=False):
    """An output name: usually ``name``, sometimes another suffix, a missing folder, or a pipe."""
    kind = "plain" if clean else draw(st.sampled_from(["plain"] * 8 + ["other", "nofolder", "fifo", "dir"]))
    if kind == "other" and alternatives:
        return draw(st.sampled_from(list(alternatives))), None
    if kind == "nofolder":
        return f"missing/{name}", None
    if kind == "fifo":
        return name, "fifo"
    if kind == "dir":
        return name, "dir"
    return name, None


# -- commands -------------------------------------------------------------------------
PLAN_OPTS = {"--lambda": ["1", "0", "3", "0.5"], "--p": ["0.5", "0", "1"], "--truth-seed": ["0", "1", "7"],
             "--m": ["1", "0", "2"], "--seed": ["0", "1"], "--max-paths": ["1000", "1", "10"],
             "--preset": ["paper", "code"], "--json": None}
MAP_POINTS = {"--start": ["0,0", "top-left", "node:0", "1,2"], "--goal": ["4,5", "bottom-right", "node:20", "3,3"]}


@st.composite
def plan_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    files, outs, special = {}, [], {}
    if draw(st.booleans()):
        name, data = draw(_file("map", clean))
        files[name] = data
        argv = ["plan", name, "--start", draw(_value(MAP_POINTS["--start"], clean)),
                "--goal", draw(_value(MAP_POINTS["--goal"], clean))]
        if draw(st.booleans()):
            argv += ["--auto-obstacles", draw(_value(["1", "2"], clean))]
            if draw(st.booleans()):
                argv += ["--radii", draw(_value(["1,1", "2,1"], clean))]
        elif draw(st.integers(0, 2)) == 0:
            gname, gdata = draw(_file("geojson", clean))
            files[gname] = gdata
            argv += ["--obstacles", gname]
        if draw(st.integers(0, 3)) == 0:
            argv.append(draw(st.sampled_from(["--xy", "--lonlat"])))
    else:
        name, sfiles = draw(_scenario_files(clean))
        files.update(sfiles)
        argv = ["plan", name]
        argv += draw(_options({"--start": ["0,0", "node:1"], "--goal": ["4,5", "node:3"]}, clean))
    argv += ["--n", draw(_value(["2", "1"], clean)), "--r", draw(_value(["2", "1", "3"], clean))]
    argv += draw(_options(PLAN_OPTS, clean))
    for opt, fname, alts in (("--preview", "p.png", ["p.tif", "p.svg", "p.pdf", "p"]),
                             ("--geojson", "r.geojson", ["r.gpx", "r.json", "r"]),
                             ("--gpx", "r.gpx", ["r.geojson", "r.xml"])):
        if draw(st.integers(0, 3)) == 0:
            out, sp = draw(_output(fname, alts, clean=clean))
            argv += [opt, out]
            outs.append(out)
            if sp:
                special[out] = sp
    return {"argv": argv, "files": files, "outputs": outs, "special": special}


@st.composite
def simulate_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, files = draw(_scenario_files(clean))
    out, sp = draw(_output("t.csv", ["t.txt", "t"], clean=clean))
    argv = ["simulate", name, "--agents", draw(_value(["sp", "sp,lambda=1:n=2:r=2", "lambda=1:n=2:r=2,rpp", "rpp"], clean)),
            "-o", out, "--no-progress"]
    if draw(st.integers(0, 2)) == 0:
        rname, rdata = draw(_file("realizations", clean))
        files[rname] = rdata
        argv += ["--realizations", rname]
    if draw(st.integers(0, 4)):
        argv += ["--trials", draw(_value(["1", "2", "3"], clean))]
    argv += draw(_options({"--seed": ["0", "5"], "--max-steps": ["50", "1", "1000"], "--jobs": ["1"],
                           "--json": None}, clean))
    return {"argv": argv, "files": files, "outputs": [out], "special": {out: sp} if sp else {}}


@st.composite
def info_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    kind = draw(st.sampled_from(["map", "map", "scenario", "dem"]))
    name, data = draw(_file(kind, clean))
    return {"argv": ["info", name] + draw(_options({"--json": None}, clean)), "files": {name: data}, "outputs": [],
            "special": {}}


@st.composite
def preview_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, data = draw(_file("map", clean))
    out, sp = draw(_output("v.png", ["v.svg", "v.tif", "v"], clean=clean))
    argv = ["preview", name, "-o", out] + draw(_options({"--top": ["3", "1"], "--json": None}, clean))
    return {"argv": argv, "files": {name: data}, "outputs": [out], "special": {out: sp} if sp else {}}


@st.composite
def scenario_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, data = draw(_file("map", clean))
    files = {name: data}
    out, sp = draw(_output("s.json", ["s.txt", "s"], clean=clean))
    argv = ["scenario", name, "--start", draw(_value(MAP_POINTS["--start"], clean)),
            "--goal", draw(_value(MAP_POINTS["--goal"], clean)), "-o", out]
    if draw(st.booleans()):
        gname, gdata = draw(_file("geojson", clean))
        files[gname] = gdata
        argv += ["--obstacles", gname]
    else:
        argv += ["--auto-obstacles", draw(_value(["1", "2"], clean))]
    argv += draw(_options({"--p": ["0.5", "0.1"], "--radii": ["1,1", "2,1"], "--name": ["x", "my map"]}, clean))
    return {"argv": argv, "files": files, "outputs": [out], "special": {out: sp} if sp else {}}


@st.composite
def build_graph_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, data = draw(_file("dem", clean))
    out, sp = draw(_output("m.npz", ["m.tif", "m", "m.json"], clean=clean))
    argv = ["build-graph", name, "-o", out, "--no-progress"]
    argv += draw(_options({"--size": ["4", "3", "5"], "--connectivity": ["4", "8"], "--visibility": ["none", "gate", "los"],
                           "--max-range": ["3", "2.5"], "--observer-height": ["0", "1.5"],
                           "--height-range": ["0,10", "none", "-5,5"], "--band": ["1", "2"],
                           "--resampling": ["average", "nearest"]}, clean))
    return {"argv": argv, "files": {name: data}, "outputs": [out], "special": {out: sp} if sp else {}}


@st.composite
def export_scenario_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    env = draw(st.sampled_from(["plateau", "plateau", "procedural", "terrain"]))
    out, sp = draw(_output("e.json", ["e.txt"], clean=clean))
    argv = ["export-scenario", env, "-o", out]
    files = {}
    if env == "terrain":
        name, data = draw(_file("dem", clean))
        files[name] = data
        argv += ["--dem", name, "--max-range", draw(_value(["3", "2"], clean))]
        argv += draw(_options({"--obstacle": ["2,2,1,1", "1,1,1,1"]}, clean))
    argv += draw(_options({"--p": ["0.5", "0.2"], "--chokepoints": ["4", "18"], "--seed": ["0", "3"],
                           "--category": ["standard", "dense"], "--size": ["12", "14"]}, clean))
    return {"argv": argv, "files": files, "outputs": [out], "special": {out: sp} if sp else {}}


@st.composite
def tune_lambda_case(draw):
    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, files = draw(_scenario_files(clean))
    argv = ["tune-lambda", name, "--trials", draw(_value(["2", "3"], clean)), "--min-trials", draw(_value(["2"], clean)),
            "--budget", draw(_value(["2", "1"], clean)), "--lambdas", draw(_value(["0.5,1", "1"], clean)), "--out", "tdir"]
    return {"argv": argv, "files": files, "outputs": ["tdir"], "special": {}}


EXPERIMENT_BAD = {"--trials": ["0", "-1", "99999999999999999999", "abc", ""],
                  "--jobs": ["0", "-1", "9223372036854775807", "x"],
                  "--seed": ["-1", "abc", "99999999999999999999"],
                  "--dask": ["tcp://127.0.0.1:1", "garbage", ""],
                  "--preset": ["bogus", ""]}


@st.composite
def experiment_case(draw):
    name = draw(st.sampled_from(["plateau", "procedural", "terrain", "ablation", "rpp-scaling", "bogus"]))
    opt = draw(st.sampled_from(sorted(EXPERIMENT_BAD)))
    out, sp = draw(st.sampled_from([("xout", None), ("xout", "file"), ("xout", "fifo"), ("missing/x", None)]))
    argv = ["experiment", name, "--out", out, "--quick", "--no-progress", opt, draw(st.sampled_from(EXPERIMENT_BAD[opt]))]
    return {"argv": argv, "files": {}, "outputs": [out], "special": {out: sp} if sp else {}, "expect_fail": True}
