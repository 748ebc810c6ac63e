"""CLI fuzz cases of the GIS commands: ``vantage`` (hostile --top, --min-separation, --within areas
and output names) and ``layers`` (hostile --memory-limit and output folders), on the seed maps."""

from __future__ import annotations

from hypothesis import strategies as st


@st.composite
def vantage_case(draw):
    from cli_cases import _file, _options, _output, _value

    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, data = draw(_file("map", clean))
    files = {name: data}
    out, sp = draw(_output("p.geojson", ["p.json", "coverage.tif", "p.txt", "p"], clean=clean))
    argv = ["vantage", name, "-o", out, "--no-progress", "--top", draw(_value(["1", "2", "3"], clean))]
    if draw(st.integers(0, 2)) == 0:
        gname, gdata = draw(_file("within", clean))
        files[gname] = gdata
        argv += ["--within", gname]
    argv += draw(_options({"--min-separation": ["0", "30", "45.5", "100"], "--memory-limit": ["1G", "64M"]}, clean))
    tif = str(_sibling(out, "coverage.tif"))
    outs = [out] if out == tif else [out, tif]
    return {"argv": argv, "files": files, "outputs": outs, "special": {out: sp} if sp else {}}


def _sibling(out, name):
    from pathlib import Path

    return Path(out).with_name(name)


@st.composite
def layers_case(draw):
    from cli_cases import _file, _options, _output

    clean = draw(st.integers(0, 9)) < 3  # a run that should succeed
    name, data = draw(_file("map", clean))
    out, sp = draw(_output("gis", ["gis.tif", "m.npz"], clean=clean))
    argv = ["layers", name, "-o", out, "--no-progress"]
    argv += draw(_options({"--memory-limit": ["1G", "64M", "20K"]}, clean))
    return {"argv": argv, "files": {name: data}, "outputs": [out], "special": {out: sp} if sp else {}}


GIS_CASES = [("cli-vantage", vantage_case), ("cli-layers", layers_case)]
