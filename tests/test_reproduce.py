"""make reproduce's quick variant: every experiment's --quick run into a temporary folder, then the
generator on a copy of docs/reproduction.md; the blocks are replaced, the text around them kept,
and rendering again changes nothing."""

from __future__ import annotations

import io
import re
import shutil
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from terrainnav.cli.main import cli
from terrainnav.errors import InvalidParameterError
from terrainnav.experiments.output import read_csv
from terrainnav.experiments.report import BLOCKS, render
from terrainnav.experiments.reproduce import RUNS, commands, reproduce

DOC = Path(__file__).resolve().parent.parent / "docs" / "reproduction.md"
BLOCK = re.compile(r"<!-- generated: (?P<name>[\w-]+) .*?-->\n(?P<body>.*?)<!-- end generated: (?P=name) -->", re.S)


def outside(text):
    """The document with every block's body cut out (the markers kept)."""
    return BLOCK.sub(lambda m: m.group(0)[:m.start("body") - m.start()] + m.group(0)[m.end("body") - m.start():],
                     text)


def bodies(text):
    return {m.group("name"): m.group("body") for m in BLOCK.finditer(text)}


@pytest.mark.slow
def test_quick_reproduce_rewrites_every_block_and_keeps_the_rest(tmp_path, monkeypatch):
    def in_process(argv):                                         # each command in this process, as its own
        monkeypatch.setattr(sys, "argv", ["terrainnav", *argv])   # command line (run.json records it)
        r = CliRunner().invoke(cli, argv)
        assert r.exit_code == 0, (argv, r.output)
        return r.exit_code

    copy = tmp_path / "reproduction.md"
    shutil.copyfile(DOC, copy)
    log = io.StringIO()
    result = reproduce(tmp_path / "runs", copy, quick=True, runner=in_process, log=log)
    assert result["failed"] == []
    assert set(result["blocks"]) == set(BLOCKS) and set(result["blocks"].values()) == {"written"}
    before, after = DOC.read_text(encoding="utf-8"), copy.read_text(encoding="utf-8")
    assert outside(after) == outside(before)                      # nothing outside the blocks changed
    old, new = bodies(before), bodies(after)
    for name in BLOCKS:
        assert new[name] != old[name], name                       # every block replaced ...
        if name != "wall-times":                                  # ... and says which runs it came from
            assert "quick run, seed 0, " in new[name] and ", commit " in new[name] and "`terrainnav experiment" in new[name], name
    assert "missing" not in log.getvalue()
    # a number of Table I from its records, and lambda = 3's gain over both SPs under it
    table = {r["agent"]: r for r in read_csv(tmp_path / "runs" / "plateau" / "table.csv")}
    assert f"| SP | 43.75 | 16.05 | 2.5 | {float(table['sp']['mean']):.2f} |" in new["table1"]
    assert "| SP (random ties) | — | — | — |" in new["table1"]     # the paper has no such SP
    lam = table["lambda=3"]
    assert (f"| Ours (λ = 3) | {float(lam['gain_sp']):+.1f} % | {float(lam['gain_sp_random']):+.1f} % |"
            .replace("-", "−") in new["table1"])
    assert "λ=3 gain vs SP | λ=3 vs SP (random ties)" in new["table4-paper"]
    status = render(copy, tmp_path / "runs", log=io.StringIO())   # idempotent
    assert status == result["blocks"] and copy.read_text(encoding="utf-8") == after


def test_a_missing_run_leaves_its_block_and_says_so(tmp_path):
    doc = tmp_path / "doc.md"
    text = ("# Title\n\nkept\n\n<!-- generated: table2 (make reproduce; do not edit) -->\nold table\n"
            "<!-- end generated: table2 -->\n\nkept too\n")
    doc.write_text(text, encoding="utf-8")
    log = io.StringIO()
    assert render(doc, tmp_path / "no-runs", log=log) == {"table2": "missing procedural"}
    assert doc.read_text(encoding="utf-8") == text
    assert "block table2 left as it was" in log.getvalue() and "procedural" in log.getvalue()


def test_commands_cover_every_run_folder_the_blocks_read():
    folders = [name for name, _ in RUNS]
    assert {n for needs, _ in BLOCKS.values() for n in needs} <= set(folders)
    cmds = dict(commands("R", quick=True, jobs=2))
    assert cmds["terrain-code"] == ["experiment", "terrain", "--preset", "code", "--out", "R/terrain-code",
                                    "--jobs", "2", "--no-progress", "--quick"]
    with pytest.raises(InvalidParameterError, match="unknown run"):
        commands("R", only=["nope"])
