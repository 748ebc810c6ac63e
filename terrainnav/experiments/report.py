"""The tables of ``docs/reproduction.md``, generated from the experiments' records.

``make reproduce`` runs every experiment into ``runs/``
(:mod:`terrainnav.experiments.reproduce`: the folder each run writes) and then
:func:`render`, which rewrites each marked block of the document from those
folders' ``table.csv``, ``maps.csv`` and ``run.json``.  A block is written as::

    <!-- generated: table1 (make reproduce; do not edit) -->
    ...the table(s), then a line naming the runs it came from...
    <!-- end generated: table1 -->

The line names each run's command, seed, commit and start time, from its
``run.json``.  Under the tables of the paper's experiments a second table
gives each λ's gain over SP under both tie rules (``sp`` and
``sp:ties=random``), from the runs' ``table.csv``.  Blocks whose runs are
missing are left as they are and reported on stderr, so a partial set of runs
refreshes what it can.  The prose around the blocks is not touched.
"""

from __future__ import annotations

import csv
import json
import re
import sys
from pathlib import Path

from .._io import atomic_open
from .output import fmt, fmt_pct, markdown_table

#: Run folders (under the runs directory) the blocks read.
RUNS = ("plateau", "plateau-code", "procedural", "procedural-code", "terrain", "terrain-code", "ablation",
        "ablation-code", "waypoints", "baselines")
#: Run options named beside a run when it set them (they change what the table holds).
_NOTED = ("trials", "rpp_limit")
_BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w-]+) .*?-->\n)(?P<body>.*?)(<!-- end generated: (?P=name) -->)",
                    re.S)


def _csv(path) -> list:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def _ms(rows, key):
    return f"{fmt(_num(rows.get(key + '_mean')))} / {fmt(_num(rows.get(key + '_std')))}"


def _label(agent):
    return {"sp": "SP", "sp:ties=random": "SP (random ties)", "rpp": "RPP"}.get(
        agent, agent.replace("lambda=", "λ = "))


def _pct(x):
    return fmt_pct(_num(x))


def _gains(rows, lead, presets) -> str:
    """The gains table under a block: one row per ``lead`` row, a pair of columns per preset.

    ``rows``: ``(lead cells, {preset: {"sp": gain, "sp_random": gain}})``.
    """
    cols = list(lead)
    for preset in presets:
        cols += [(f"{preset}_sp", f"gain vs SP ({preset} preset)", _pct),
                 (f"{preset}_sp_random", f"vs SP, random ties ({preset} preset)", _pct)]
    body = []
    for cells, by in rows:
        row = dict(cells)
        for preset, g in by.items():
            row[f"{preset}_sp"], row[f"{preset}_sp_random"] = g.get("sp"), g.get("sp_random")
        body.append(row)
    return markdown_table(body, cols)


def table1(runs):
    paper, code = _csv(runs["plateau"] / "table.csv"), _csv(runs["plateau-code"] / "table.csv")
    by_code = {r["agent"]: r for r in code}
    rows = []
    for r in paper:
        c = by_code.get(r["agent"], {})
        rows.append({"a": r["label"], "pm": r["paper_mean"] or "nan", "ps": r["paper_std"] or "nan",
                     "pms": r["paper_ms"] or "nan",
                     "m": r["mean"], "s": r["std"], "ms": r["runtime_ms"], "cm": c.get("mean") or "nan",
                     "cs": c.get("std") or "nan", "cms": c.get("runtime_ms") or "nan", "n": r["n_runs"]})
    f2, f1 = (lambda x: fmt(_num(x))), (lambda x: fmt(_num(x), 1))
    cols = [("a", "Agent", str), ("pm", "paper μ", f2), ("ps", "paper σ", f2), ("pms", "paper ms", f1),
            ("m", "ours μ (paper preset)", f2), ("s", "σ", f2), ("ms", "ms", f1),
            ("cm", "ours μ (code preset)", f2), ("cs", "σ", f2), ("cms", "ms", f1), ("n", "Num. Runs", str)]
    gains = [([("a", r["label"])], {"paper": {"sp": r.get("gain_sp"), "sp_random": r.get("gain_sp_random")},
                                    "code": {"sp": by_code.get(r["agent"], {}).get("gain_sp"),
                                             "sp_random": by_code.get(r["agent"], {}).get("gain_sp_random")}})
             for r in paper if r["agent"].startswith("lambda=")]
    return markdown_table(rows, cols) + "\n\n" + _gains(gains, [("a", "Agent", str)], ("paper", "code"))


def table2(runs):
    paper, code = _csv(runs["procedural"] / "table.csv"), _csv(runs["procedural-code"] / "table.csv")
    by_code = {(r["category"], r["agent"]): r for r in code}
    rows = []
    for r in paper:
        c = by_code.get((r["category"], r["agent"]), {})
        rows.append({"cat": r["category"], "a": _label(r["agent"]), "pm": r["paper_mean"] or "nan",
                     "ps": r["paper_std"] or "nan", "pr": r["paper_runs"] or "—", "m": r["mean"], "s": r["std"],
                     "n": r["n_runs"], "cm": c.get("mean"),
                     "cs": c.get("std"), "cn": c.get("n_runs", "")})
    f2 = lambda x: fmt(_num(x))  # noqa: E731
    cols = [("cat", "Category", str), ("a", "Agent", str), ("pm", "paper μ", f2), ("ps", "paper σ", f2),
            ("pr", "paper runs", str), ("m", "ours μ (paper)", f2), ("s", "σ", f2), ("n", "runs", str),
            ("cm", "ours μ (code)", f2), ("cs", "σ", f2), ("cn", "runs", str)]
    gains = [([("cat", r["category"]), ("a", _label(r["agent"]))],
              {"paper": {"sp": r.get("gain_sp"), "sp_random": r.get("gain_sp_random")},
               "code": {k: by_code.get((r["category"], r["agent"]), {}).get(f"gain_{k}") for k in ("sp", "sp_random")}})
             for r in paper if r["agent"].startswith("lambda=") and r["agent"] != "lambda=0"]
    return markdown_table(rows, cols) + "\n\n" + _gains(gains, [("cat", "Category", str), ("a", "Agent", str)],
                                                          ("paper", "code"))


def _verdicts(maps, category, tol=1e-9):
    c = {"better": 0, "equal": 0, "worse": 0}
    for m in maps:
        if m["category"] != category:
            continue
        d = _num(m["mean_lambda0"]) - _num(m["mean_lambda3"])
        if d == d:
            c["better" if d > tol else "worse" if d < -tol else "equal"] += 1
    return f"{c['better']} / {c['equal']} / {c['worse']}"


def fig5(runs):
    paper, code = _csv(runs["procedural"] / "maps.csv"), _csv(runs["procedural-code"] / "maps.csv")
    cats = list(dict.fromkeys(m["category"] for m in paper))
    rows = [{"c": c, "p": _verdicts(paper, c), "k": _verdicts(code, c)} for c in cats]
    return markdown_table(rows, [("c", "category", str), ("p", "paper preset", str), ("k", "code preset", str)])


def _sweep(rows, agents, preset):
    agents = [a for a in agents if rows and f"{a}_mean" in rows[0]]
    has_paper = {a: any(r.get(f"paper_{a}_mean") not in (None, "") for r in rows) for a in agents}
    out = []
    for r in rows:
        row = {"p": f"{_num(r['p']):g}", "n": r["n_runs"]}
        for a in agents:
            row[f"{a}_paper"] = _ms(r, f"paper_{a}")
            row[f"{a}_ours"] = _ms(r, a)
        out.append(row)
    cols = [("p", "p", str)]
    for a in agents:
        lab = {"sp": "sp", "sp_random": "sp (random ties)"}.get(a, a.replace("lambda", "λ="))
        cols += [(f"{a}_paper", f"{lab} paper", str)] if has_paper[a] else []
        cols += [(f"{a}_ours", f"{lab} ours", str)]
    table = markdown_table(out, cols + [("n", "Num. Runs", str)])
    lams = [a for a in agents if a.startswith("lambda") and rows and f"{a}_gain_sp" in rows[0]]
    if not lams:
        return table
    gains = [{"p": f"{_num(r['p']):g}",
              **{f"{a}_{b}": r.get(f"{a}_gain_{b}") for a in lams for b in ("sp", "sp_random")}} for r in rows]
    cols = [("p", "p", str)]
    for a in lams:
        lab = a.replace("lambda", "λ=")
        cols += [(f"{a}_sp", f"{lab} gain vs SP", _pct), (f"{a}_sp_random", f"{lab} vs SP (random ties)", _pct)]
    note = f"Gains ({preset} preset): (SP − λ) / SP of the mean costs."
    return table + "\n\n" + markdown_table(gains, cols) + "\n\n" + note


def sweep_block(run, agents):
    preset = "code" if run.endswith("-code") else "paper"
    return lambda runs: _sweep(_csv(runs[run] / "table.csv"), (*agents, "sp_random"), preset)


def wall_times(runs):
    rows = []
    for name in ("plateau", "procedural", "terrain", "ablation", "plateau-code", "procedural-code", "terrain-code",
                 "ablation-code", "waypoints", "baselines"):
        path = runs[name] / "run.json"
        info = json.loads(path.read_text())
        opts = info.get("options", {})
        rows.append({"e": info["experiment"], "p": opts.get("preset", "paper"),
                     "w": f"{info['wall_time_s']:.0f} s", "t": opts.get("trials", ""),
                     "q": "quick" if info.get("quick") else "full", "g": info.get("versions", {}).get("git") or ""})
    return markdown_table(rows, [("e", "experiment", str), ("p", "preset", str), ("w", "wall time", str),
                                 ("t", "trials", str), ("q", "run", str), ("g", "commit", str)])


def baselines(runs):
    text = (runs["baselines"] / "table.md").read_text(encoding="utf-8")
    return "\n".join(line for line in text.splitlines() if line.startswith("|"))


#: Block name -> (runs it reads, function of the run folders giving the Markdown).
BLOCKS = {
    "table1": (("plateau", "plateau-code"), table1),
    "table2": (("procedural", "procedural-code"), table2),
    "fig5": (("procedural", "procedural-code"), fig5),
    "table3-paper": (("terrain",), sweep_block("terrain", ("sp", "lambda1", "lambda3"))),
    "table3-code": (("terrain-code",), sweep_block("terrain-code", ("sp", "lambda1", "lambda3"))),
    "table4-paper": (("ablation",), sweep_block("ablation", ("sp", "lambda0", "lambda3", "lambda10"))),
    "table4-code": (("ablation-code",), sweep_block("ablation-code", ("sp", "lambda0", "lambda3", "lambda10"))),
    "baselines": (("baselines",), baselines),
    "wall-times": (tuple(RUNS), wall_times),     # the wall times of one whole set of runs
}


def run_command(info) -> str:
    """The command of a ``run.json``, with the program named ``terrainnav`` however it was started.

    >>> run_command({"command": "main.py experiment ablation --out runs/ablation"})
    'terrainnav experiment ablation --out runs/ablation'
    """
    words = str(info.get("command") or "").split()
    if words and words[0] in ("main.py", "__main__.py", "terrainnav"):
        words[0] = "terrainnav"
    return " ".join(words) or f"terrainnav experiment {info.get('experiment', '?')}"


def _provenance(runs, names) -> str:
    parts = []
    for n in names:
        info = json.loads((runs[n] / "run.json").read_text())
        git = info.get("versions", {}).get("git") or "unknown commit"
        kind = "quick" if info.get("quick") else "full"
        opts = info.get("options", {})
        extra = "".join(f", {k}={opts[k]}" for k in _NOTED if opts.get(k) is not None)
        parts.append(f"`{run_command(info)}` ({kind} run, seed {info['seed']}{extra}, commit {git}, "
                     f"started {info['started_utc']})")
    return "From " + "; ".join(parts) + "." if parts else ""


def render(doc, runs_dir, *, out=None, log=None) -> dict:
    """Rewrite the generated blocks of ``doc`` from the runs in ``runs_dir``; returns ``{block: status}``.

    ``status`` is ``"written"`` or ``"missing <run>"`` (the block is left as
    it was, and a line on ``log`` -- default stderr -- says so).  ``out``
    (default ``doc``) is where the document is written.  Rendering twice from
    the same runs gives the same document.
    """
    log = sys.stderr if log is None else log
    doc = Path(doc)
    base = Path(runs_dir)
    runs = {n: base / n for n in RUNS}
    text = doc.read_text(encoding="utf-8")
    status = {}

    def fill(m):
        name = m.group("name")
        if name not in BLOCKS:
            status[name] = "unknown block"
            print(f"{doc}: block {name} left as it was: no generator knows it", file=log)
            return m.group(0)
        needs, fn = BLOCKS[name]
        missing = [n for n in needs if not (runs[n] / "run.json").is_file()]
        if missing:
            status[name] = f"missing {missing[0]}"
            print(f"{doc}: block {name} left as it was: no run in {runs[missing[0]]} (no run.json)",
                  file=log)
            return m.group(0)
        body = fn(runs) + "\n"
        prov = _provenance(runs, needs) if name != "wall-times" else ""
        if prov:
            body += "\n" + prov + "\n"
        status[name] = "written"
        return m.group(1) + body + m.group(4)

    new = _BLOCK.sub(fill, text)
    with atomic_open(Path(out) if out is not None else doc, "w") as fh:
        fh.write(new)
    return status


def main(argv=None) -> int:
    """``python -m terrainnav.experiments.report DOC RUNS_DIR``: render and print each block's status."""
    args = sys.argv[1:] if argv is None else list(argv)
    if len(args) != 2:
        print("usage: python -m terrainnav.experiments.report DOC RUNS_DIR", file=sys.stderr)
        return 2
    for name, st in render(args[0], args[1]).items():
        print(f"{name}: {st}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
