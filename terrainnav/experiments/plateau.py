"""Table I: SP, RPP and lambda = 3 on the plateau map at p = 0.5 (paper §V-A).

Full run: 128 seeds (realisations).  ``--quick``: 6 realisations on a map with
only 6 chokepoints (so RPP's 2^N worlds stay small).  The RPP row comes from
``terrainnav.planning.rpp``; without it the row says so.
"""

from __future__ import annotations

import importlib.util

from . import common as C

AGENTS = ("sp", "rpp", "lambda=3")
LABELS = {"sp": "SP", "rpp": "RPP", "lambda=3": "Ours (λ = 3)"}
#: The paper's Table I: mean, std, runtime (ms).
PAPER = {"sp": (43.75, 16.05, 2.5), "rpp": (34.00, 0.00, 11083), "lambda=3": (36.00, 6.00, 94.2)}


def rpp_available() -> bool:
    return importlib.util.find_spec("terrainnav.planning.rpp") is not None


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, p=0.5, n_chokepoints=None, chunk=16, agents=None, **options) -> dict:
    """Run Table I into ``out_dir``; returns the ``run.json`` dict.

    RPP does not read the method preset, so under ``preset="code"`` it is not
    run again unless ``agents`` names it (its row says so).
    """
    clock = C.Clock()
    out = C.prepare_out_dir(out_dir)
    trials = (6 if quick else 128) if trials is None else int(trials)
    n_chokepoints = (6 if quick else 18) if n_chokepoints is None else int(n_chokepoints)
    if agents is None:
        agents = [a for a in AGENTS if a != "rpp" or (rpp_available() and preset == "paper")]
    agents = list(agents)
    spec = ("plateau", {"p": float(p), "n_chokepoints": n_chokepoints})
    scenario = C.build_scenario(*spec)
    real = C.draw_realizations(scenario, trials, seed, 0)
    units = []
    for ai, agent in enumerate(agents):
        for k in range(0, trials, chunk):
            units.append({"scenario": spec, "agents": [agent], "realizations": real[k:k + chunk],
                          "seed": C.unit_seed(seed, 1, ai, k), "trial0": k, "preset": preset,
                          "extra": {"p": float(p), "map": "plateau"}})
    parts = C.run_units(C.simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc="plateau")
    records = sorted((r for part in parts for r in part), key=lambda r: (r["trial"], agents.index(r["agent"])))
    C.write_trials(out, records)
    summary = {row["agent"]: row for row in C.summarize(records)}
    rows = []
    for agent in AGENTS:
        s = summary.get(agent)
        pm, ps, pt = PAPER[agent]
        row = {"agent": agent, "label": LABELS[agent], "paper_mean": pm, "paper_std": ps, "paper_ms": pt}
        if s is None:
            row["note"] = ("not run: terrainnav.planning.rpp is not installed" if not rpp_available() else
                           "not run: RPP does not depend on the preset (see the paper-preset run)"
                           if preset != "paper" else "not run")
        else:
            row.update(mean=s["mean"], std=s["std"], runtime_ms=s["plan_ms"], n_runs=s["n_runs"],
                       n_trials=s["n_trials"], n_disconnected=s["n_disconnected"], n_failed=s["n_failed"])
        rows.append(row)
    cols = [("label", "Agent", str), ("mean", "Mean μ", C.fmt), ("std", "Std Dev σ", C.fmt),
            ("runtime_ms", "Runtime (ms)", lambda x: C.fmt(x, 1)), ("n_runs", "Num. Runs", str),
            ("paper_mean", "paper μ", C.fmt), ("paper_std", "paper σ", C.fmt),
            ("paper_ms", "paper ms", lambda x: C.fmt(x, 1)), ("note", "Note", str)]
    C.write_table(out, rows, cols, title=f"Table I — plateau map, p = {p:g}, {trials} seeds (preset {preset})",
                  notes=[f"{n_chokepoints} chokepoints; runtime is the mean planning time per mission. "
                         "Means and stds are over the connected runs (Num. Runs)."])
    _figure(out, scenario)
    return C.write_run_json(out, "plateau", seed=seed, quick=quick, clock=clock,
                            options={"trials": trials, "p": p, "n_chokepoints": n_chokepoints,
                                     "preset": preset, "jobs": jobs, "dask": dask, "agents": agents,
                                     **options})


def _figure(out, scenario):
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..plot import save_preview

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    draw_plateau_map(scenario, ax)
    ax.set_title(f"{scenario.name}: {scenario.n_obstacles} chokepoints")
    save_preview(out / "plateau_map.png", fig, dpi=150, min_width_px=900)
    plt.close(fig)


def draw_plateau_map(scenario, ax, *, blocked=(), legend=True):
    """Draw a plateau-map scenario on ``ax`` (grid coordinates, row 0 on top).

    Plateau cells are shaded, edges drawn as thin lines, entry edges (cost 3)
    thick, chokepoints in red (solid when in ``blocked``, dashed otherwise),
    start a circle and goal a star.  Returns ``ax``.
    """
    import numpy as np
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D

    g = scenario.graph
    labels = np.asarray(scenario.meta["labels"])
    h, w = labels.shape
    ax.imshow(labels >= 0, cmap=ListedColormap(["#ffffff", "#bdbdbd"]), origin="upper",
              extent=(-0.5, w - 0.5, h - 0.5, -0.5), interpolation="nearest")
    rc = g.node_rc
    cost = g.cost[g.slots(g.edges[:, 0], g.edges[:, 1])]
    choke = {int(e): i for i, o in enumerate(scenario.obstacles) for e in o.edges}
    blocked = {int(i) for i in blocked}
    for e, (u, v) in enumerate(g.edges):
        (r1, c1), (r2, c2) = rc[u], rc[v]
        if e in choke:
            ls = "-" if choke[e] in blocked else (0, (2, 1.5))
            ax.plot([c1, c2], [r1, r2], color="#D55E00", lw=3.2, ls=ls, zorder=3)
            ax.scatter([(c1 + c2) / 2], [(r1 + r2) / 2], marker="x", s=30, color="#D55E00", zorder=4,
                       linewidths=1.6)
        elif cost[e] > 1:
            ax.plot([c1, c2], [r1, r2], color="#0072B2", lw=3.2, zorder=2)
        else:
            ax.plot([c1, c2], [r1, r2], color="#7f7f7f", lw=0.8, zorder=1)
    ax.scatter(rc[:, 1], rc[:, 0], s=6, color="#4d4d4d", zorder=2)
    (sr, sc), (gr, gc) = rc[scenario.start], rc[scenario.goal]
    ax.scatter([sc], [sr], s=160, marker="o", color="#009E73", edgecolor="k", zorder=4)
    ax.scatter([gc], [gr], s=260, marker="*", color="#F0E442", edgecolor="k", zorder=4)
    ax.set_xlim(-0.7, w - 0.3); ax.set_ylim(h - 0.3, -0.7)
    ax.set_aspect("equal"); ax.set_xticks(range(w)); ax.set_yticks(range(h))
    ax.tick_params(labelsize=7)
    if legend:
        handles = [Line2D([], [], color="#bdbdbd", lw=8, label="plateau (sees all edges within and around)"),
                   Line2D([], [], color="#0072B2", lw=3.2, label="entry edge (cost 3)"),
                   Line2D([], [], color="#D55E00", lw=3.2, ls=(0, (2, 1.5)), marker="x",
                          label="chokepoint (blocked w.p. p)"),
                   Line2D([], [], color="#7f7f7f", lw=0.8, label="edge (cost 1)"),
                   Line2D([], [], marker="o", color="#009E73", mec="k", ls="", ms=10, label="start"),
                   Line2D([], [], marker="*", color="#F0E442", mec="k", ls="", ms=14, label="goal")]
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.05), ncol=2, fontsize=8,
                  frameon=False)
    return ax
