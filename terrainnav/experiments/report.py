"""The tables of ``docs/reproduction.md``, generated from the experiments' records.

``make reproduce`` runs every experiment into ``runs/`` (:data:`RUNS`: the
folder each run writes) and then :func:`render`, which rewrites each marked
block of the document from those folders' ``table.csv``, ``maps.csv`` and
``run.json``.  A block is written as::

    <!-- generated: table1 (make reproduce; do not edit) -->
    ...the table, then a line naming the runs it came from...
    <!-- end generated: table1 -->

Blocks whose runs are missing are left as they are and reported, so a
partial set of runs refreshes what it can.  The prose around the blocks is
not touched.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

from .._io import atomic_open
from .output import fmt, markdown_table

#: Run folder (under the runs directory) -> the command that writes it.
RUNS = {
    "plateau": "terrainnav experiment plateau --out runs/plateau",
    "plateau-code": "terrainnav experiment plateau --preset code --out runs/plateau-code",
    "procedural": "terrainnav experiment procedural --out runs/procedural",
    "procedural-code": "terrainnav experiment procedural --preset code --out runs/procedural-code",
    "terrain": "terrainnav experiment terrain --out runs/terrain",
    "terrain-code": "terrainnav experiment terrain --preset code --out runs/terrain-code",
    "ablation": "terrainnav experiment ablation --out runs/ablation",
    "ablation-code": "terrainnav experiment ablation --preset code --out runs/ablation-code",
    "baselines": "terrainnav experiment baselines --out runs/baselines",
}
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
    return {"sp": "SP", "sp:ties=random": "SP (ties=random)", "rpp": "RPP"}.get(
        agent, agent.replace("lambda=", "λ = "))


def table1(runs):
    paper, code = _csv(runs["plateau"] / "table.csv"), _csv(runs["plateau-code"] / "table.csv")
    by_code = {r["agent"]: r for r in code}
    rows = []
    for r in paper:
        c = by_code.get(r["agent"], {})
        rows.append({"a": r["label"], "pm": r["paper_mean"], "ps": r["paper_std"], "pms": r["paper_ms"],
                     "m": r["mean"], "s": r["std"], "ms": r["runtime_ms"], "cm": c.get("mean") or "nan",
                     "cs": c.get("std") or "nan", "cms": c.get("runtime_ms") or "nan", "n": r["n_runs"]})
    f2, f1 = (lambda x: fmt(_num(x))), (lambda x: fmt(_num(x), 1))
    cols = [("a", "Agent", str), ("pm", "paper μ", f2), ("ps", "paper σ", f2), ("pms", "paper ms", f1),
            ("m", "ours μ (paper preset)", f2), ("s", "σ", f2), ("ms", "ms", f1),
            ("cm", "ours μ (code preset)", f2), ("cs", "σ", f2), ("cms", "ms", f1), ("n", "Num. Runs", str)]
    return markdown_table(rows, cols)


def table2(runs):
    paper, code = _csv(runs["procedural"] / "table.csv"), _csv(runs["procedural-code"] / "table.csv")
    by_code = {(r["category"], r["agent"]): r for r in code}
    rows = []
    for r in paper:
        c = by_code.get((r["category"], r["agent"]), {})
        rows.append({"cat": r["category"], "a": _label(r["agent"]), "pm": r["paper_mean"], "ps": r["paper_std"],
                     "pr": r["paper_runs"], "m": r["mean"], "s": r["std"], "n": r["n_runs"], "cm": c.get("mean"),
                     "cs": c.get("std"), "cn": c.get("n_runs", "")})
    f2 = lambda x: fmt(_num(x))  # noqa: E731
    cols = [("cat", "Category", str), ("a", "Agent", str), ("pm", "paper μ", f2), ("ps", "paper σ", f2),
            ("pr", "paper runs", str), ("m", "ours μ (paper)", f2), ("s", "σ", f2), ("n", "runs", str),
            ("cm", "ours μ (code)", f2), ("cs", "σ", f2), ("cn", "runs", str)]
    return markdown_table(rows, cols)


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


def _sweep(rows, agents):
    out = []
    for r in rows:
        row = {"p": f"{_num(r['p']):g}", "n": r["n_runs"]}
        for a in agents:
            row[f"{a}_paper"] = _ms(r, f"paper_{a}")
            row[f"{a}_ours"] = _ms(r, a)
        out.append(row)
    cols = [("p", "p", str)]
    for a in agents:
        lab = "sp" if a == "sp" else a.replace("lambda", "λ=")
        cols += [(f"{a}_paper", f"{lab} paper", str), (f"{a}_ours", f"{lab} ours", str)]
    return markdown_table(out, cols + [("n", "Num. Runs", str)])


def sweep_block(run, agents):
    return lambda runs: _sweep(_csv(runs[run] / "table.csv"), agents)


def wall_times(runs):
    rows = []
    for name in ("plateau", "procedural", "terrain", "ablation", "plateau-code", "procedural-code", "terrain-code",
                 "ablation-code", "baselines"):
        path = runs[name] / "run.json"
        if not path.is_file():
            continue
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


def _provenance(runs, names) -> str:
    parts = []
    for n in names:
        info = json.loads((runs[n] / "run.json").read_text())
        git = info.get("versions", {}).get("git") or "unknown commit"
        kind = "quick" if info.get("quick") else "full"
        opts = info.get("options", {})
        extra = "".join(f", {k}={opts[k]}" for k in _NOTED if opts.get(k) is not None)
        parts.append(f"`{RUNS[n]}` ({kind} run, seed {info['seed']}{extra}, {git}, {info['started_utc']})")
    return "From " + "; ".join(parts) + "." if parts else ""


def render(doc, runs_dir, *, out=None) -> dict:
    """Rewrite the generated blocks of ``doc`` from the runs in ``runs_dir``; returns ``{block: status}``.

    ``status`` is ``"written"`` or ``"missing <run>"`` (the block is left as
    it was).  ``out`` (default ``doc``) is where the document is written.
    """
    doc = Path(doc)
    base = Path(runs_dir)
    runs = {n: base / n for n in RUNS}
    text = doc.read_text(encoding="utf-8")
    status = {}

    def fill(m):
        name = m.group("name")
        if name not in BLOCKS:
            status[name] = "unknown block"
            return m.group(0)
        needs, fn = BLOCKS[name]
        missing = [n for n in needs if not (runs[n] / "run.json").is_file()]
        if missing:
            status[name] = f"missing {missing[0]}"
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
    import sys

    args = sys.argv[1:] if argv is None else list(argv)
    if len(args) != 2:
        print("usage: python -m terrainnav.experiments.report DOC RUNS_DIR", file=sys.stderr)
        return 2
    for name, st in render(args[0], args[1]).items():
        print(f"{name}: {st}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
