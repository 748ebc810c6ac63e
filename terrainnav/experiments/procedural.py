"""Table II and Fig. 5: lambda = 0 against lambda = 3 on generated plateau maps (paper §V-B).

Full run: every category but ``six`` has 45 maps (15 each of sizes 12, 14,
16), ``six`` 15 maps of size 16; 200 realisations per map.  ``--quick``: one
map per category (size 12; ``six`` 16), 4 realisations each.

Outputs besides the table: ``maps.csv`` (per map: size, draws, chokepoints,
both means and the improvement), ``improvement.png`` (Fig. 5: per category
the better/equal/worse pie and the histogram of non-zero per-map
improvements) and ``maps.png`` (one example map per category).

λ = 0 is SP under the searches' fixed tie rule; SP under random tie-breaks
(``sp:ties=random``) flies beside it, and λ = 3's rows give its gain over both.
"""

from __future__ import annotations

import csv

from .. import plot
from .._io import atomic_open
from ..envs.procedural import CATEGORIES
from ..pool import run_units
from ..records import summarize
from ..seeds import derived_seed
from .output import (Clock, fmt, fmt_pct, gain_pct, prepare_out_dir, run_counts, write_run_json, write_table,
                     write_trials)
from .units import draw_block, environment_scenario, simulate_unit

#: λ = 0 is SP (index ties); SP under random tie-breaks comes last, so the others keep their seeds.
AGENTS = ("lambda=0", "lambda=3", "sp:ties=random")
#: The baselines λ = 3's gain is stated against, and their table keys.
GAINS = {"lambda=0": "gain_sp", "sp:ties=random": "gain_sp_random"}
ORDER = ("dense", "lowblock", "six", "standard")
#: The paper's Table II: category -> ((mean, std) λ=0, (mean, std) λ=3, runs) (none for random ties).
PAPER = {
    "dense": ((44.29, 16.40), (43.13, 15.62), 8653),
    "lowblock": ((42.25, 17.25), (41.68, 17.94), 8718),
    "six": ((42.39, 15.80), (43.91, 16.59), 2950),
    "standard": ((43.99, 15.89), (42.58, 16.59), 8681),
    "overall": ((43.39, 16.48), (42.61, 16.76), 29002),
}


def map_list(quick: bool, maps_per_size=None) -> list:
    """``(category, size, index)`` of every map of the run."""
    per = (1 if quick else 15) if maps_per_size is None else int(maps_per_size)
    out = []
    for cat in ORDER:
        sizes = CATEGORIES[cat]["sizes"]
        if quick:
            sizes = sizes[:1]
        for size in sizes:
            out += [(cat, size, i) for i in range(per)]
    return out


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, maps_per_size=None, **options) -> dict:
    """Run Table II and Fig. 5 into ``out_dir``; returns the ``run.json`` dict."""
    clock = Clock()
    out = prepare_out_dir(out_dir)
    trials = (4 if quick else 200) if trials is None else int(trials)
    maps = map_list(quick, maps_per_size)
    units, info = [], []
    for mi, (cat, size, i) in enumerate(maps):
        ci = ORDER.index(cat)
        spec = ("procedural", {"category": cat, "size": int(size), "map_seed": derived_seed(seed, 10, ci, size, i)})
        scen = environment_scenario(*spec)
        real = draw_block(scen, trials, seed, 11, ci, size, i)
        info.append({"map": mi, "category": cat, "size": size, "index": i, "draws": scen.meta["draws"],
                     "chokepoints": scen.n_obstacles, "coverage": scen.meta["coverage"]})
        for ai, agent in enumerate(AGENTS):
            units.append({"scenario": spec, "agents": [agent], "realizations": real,
                          "seed": derived_seed(seed, 12, ci, size, i, ai), "trial0": 0, "preset": preset,
                          "extra": {"p": scen.obstacles[0].p, "category": cat, "size": int(size), "map": mi}})
    parts = run_units(simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc="procedural")
    records = sorted((r for part in parts for r in part),
                     key=lambda r: (r.extra["map"], r.trial, AGENTS.index(r.agent)))
    write_trials(out, records)
    rows = []
    by_cat = {(r["category"], r["agent"]): r for r in summarize(records, by=("category", "agent"))}
    overall = {r["agent"]: r for r in summarize(records, by=("agent",))}
    for cat in ORDER + ("overall",):
        for ai, agent in enumerate(AGENTS):
            s = overall[agent] if cat == "overall" else by_cat.get((cat, agent))
            if s is None:
                continue
            pm, ps = PAPER[cat][ai] if ai < 2 else (None, None)
            n = run_counts(s)
            row = {"category": cat, "agent": agent, "mean": s["mean"], "std": s["std"],
                   "n_runs": n["n_runs"], "n_trials": n["n_trials"], "n_failed": n["n_failed"],
                   "paper_mean": pm, "paper_std": ps, "paper_runs": PAPER[cat][2] if ai < 2 else None}
            if agent == "lambda=3":
                for base, key in GAINS.items():
                    b = overall.get(base) if cat == "overall" else by_cat.get((cat, base))
                    row[key] = gain_pct(b["mean"] if b else None, s["mean"])
            rows.append(row)
    cols = [("category", "Category", str.capitalize), ("agent", "Agent", _agent_label),
            ("mean", "Mean μ", fmt), ("std", "Std Dev σ", fmt),
            ("gain_sp", "gain vs λ = 0 (SP)", fmt_pct), ("gain_sp_random", "gain vs SP (random ties)", fmt_pct),
            ("n_runs", "Num. Runs", str),
            ("paper_mean", "paper μ", fmt), ("paper_std", "paper σ", fmt), ("paper_runs", "paper runs", str)]
    per_map = _per_map(records, info)
    _write_maps_csv(out, per_map)
    counts = {cat: _verdicts([m for m in per_map if m["category"] == cat]) for cat in ORDER}
    note = "; ".join(f"{cat}: {c['better']} better / {c['equal']} equal / {c['worse']} worse"
                     for cat, c in counts.items())
    write_table(out, rows, cols, title=f"Table II — procedural maps, {len(maps)} maps x {trials} "
                                       f"realisations (preset {preset})",
                notes=["Means and stds over the connected runs (Num. Runs). A gain is (baseline − λ = 3) / "
                       "baseline of the mean costs; λ = 0 is SP breaking ties by the searches' fixed rule.",
                       f"Maps where λ = 3 beats λ = 0 (mean cost): {note}."])
    plot.procedural_improvement_figure(per_map, counts, out / "improvement.png")
    examples = [environment_scenario("procedural", {"category": c, "size": s,
                                                    "map_seed": derived_seed(seed, 10, ORDER.index(c), s, i)})
                for c, s, i in _first_maps(maps)]
    plot.procedural_maps_figure(examples, out / "maps.png")
    return write_run_json(out, "procedural", seed=seed, quick=quick, clock=clock,
                          options={"trials": trials, "maps": len(maps), "preset": preset, "jobs": jobs,
                                   "dask": dask, **options},
                          extra={"draws": {m["map"]: m["draws"] for m in info}})


def _agent_label(agent):
    return "SP (random ties)" if agent == "sp:ties=random" else agent.replace("lambda=", "λ = ")


def _first_maps(maps):
    seen, out = set(), []
    for c, s, i in maps:
        if c not in seen:
            seen.add(c)
            out.append((c, s, i))
    return out


def _per_map(records, info):
    summ = {(r["map"], r["agent"]): r for r in summarize(records, by=("map", "agent"))}
    out = []
    for m in info:
        a, b = summ[(m["map"], "lambda=0")], summ[(m["map"], "lambda=3")]
        n_runs = run_counts(a)["n_runs"]
        imp = (a["mean"] - b["mean"]) / a["mean"] * 100.0 if n_runs else float("nan")
        row = {**m, "n_runs": n_runs, "mean_lambda0": a["mean"], "mean_lambda3": b["mean"], "improvement_pct": imp}
        r = summ.get((m["map"], "sp:ties=random"))
        if r is not None:
            row["mean_sp_random"] = r["mean"]
        out.append(row)
    return out


def _verdicts(maps, tol=1e-9):
    c = {"better": 0, "equal": 0, "worse": 0}
    for m in maps:
        d = m["mean_lambda0"] - m["mean_lambda3"]
        if d != d:          # no connected run
            continue
        c["better" if d > tol else "worse" if d < -tol else "equal"] += 1
    return c


def _write_maps_csv(out, per_map):
    cols = list(per_map[0]) if per_map else []
    with atomic_open(out / "maps.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for m in per_map:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in m.items()})
