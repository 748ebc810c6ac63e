"""The paper experiments' figures, drawn from what a run produced: scenarios, missions, table rows.

Each ``*_figure`` function writes one image (``save_preview``: atomic,
>= 150 dpi) and closes its figure; :func:`draw_plateau_map` draws on a given
Axes.  None of them flies a mission: the experiments hand over the missions
and rows they made.
"""

from __future__ import annotations

import math

import numpy as np

from .frame import OKABE_ITO, save_preview, use_file_backend
from .mission import plot_mission

#: Verdict colours of the per-map comparison (Okabe-Ito green, grey, vermillion).
VERDICT_COLOURS = {"better": "#009E73", "equal": "#bdbdbd", "worse": "#D55E00"}


def draw_plateau_map(scenario, ax, *, blocked=(), legend=True):
    """Draw a plateau-map scenario on ``ax`` (grid coordinates, row 0 on top).

    Plateau cells are shaded, edges drawn as thin lines, entry edges (cost 3)
    thick, chokepoints in red (solid when in ``blocked``, dashed otherwise),
    start a circle and goal a star.  Returns ``ax``.
    """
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


def plateau_map_figure(scenario, path):
    """Table I's map: the plateau scenario with its chokepoints, titled with their number."""
    use_file_backend()
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    draw_plateau_map(scenario, ax)
    ax.set_title(f"{scenario.name}: {scenario.n_obstacles} chokepoints")
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)


def procedural_improvement_figure(per_map, verdicts, path):
    """Fig. 5: per category, the share of maps where λ = 3 beats λ = 0 (pie) and the non-zero improvements.

    ``per_map``: rows with ``category``, ``mean_lambda0``, ``mean_lambda3`` and
    ``improvement_pct``; ``verdicts``: category -> counts of ``better``,
    ``equal``, ``worse`` maps, in the order the categories are drawn (those
    without maps are left out).
    """
    use_file_backend()
    import matplotlib.pyplot as plt

    cats = [c for c in verdicts if any(m["category"] == c for m in per_map)]
    fig, axes = plt.subplots(2, len(cats), figsize=(3.2 * len(cats), 6.2), squeeze=False)
    for j, cat in enumerate(cats):
        ms = [m for m in per_map if m["category"] == cat]
        v = verdicts[cat]
        keys = [k for k in ("better", "equal", "worse") if v[k]]
        axp = axes[0, j]
        axp.pie([v[k] for k in keys], labels=[f"{k}\n{v[k]}" for k in keys],
                colors=[VERDICT_COLOURS[k] for k in keys], autopct="%1.0f%%", textprops={"fontsize": 8},
                wedgeprops={"edgecolor": "white"})
        axp.set_title(cat.capitalize())
        axh = axes[1, j]
        imps = [m["improvement_pct"] for m in ms if abs(m["mean_lambda0"] - m["mean_lambda3"]) > 1e-9]
        if imps:
            axh.hist(imps, bins=min(15, max(3, len(imps))), color="#0072B2", edgecolor="white")
        axh.axvline(0, color="k", lw=0.8)
        axh.set_xlabel("improvement of λ = 3 over λ = 0 (%)", fontsize=8)
        axh.set_ylabel("maps", fontsize=8)
        axh.tick_params(labelsize=7)
    fig.suptitle("Per-map improvement of λ = 3 over λ = 0 (top: share of maps; bottom: non-zero improvements)",
                 fontsize=10)
    fig.tight_layout()
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)


def procedural_maps_figure(scenarios, path):
    """One generated plateau map per category, titled with its size, chokepoints and plateau share."""
    use_file_backend()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 4.6), squeeze=False)
    for ax, s in zip(axes[0], scenarios):
        draw_plateau_map(s, ax, legend=False)
        ax.set_title(f"{s.meta['category']} {s.meta['size']}x{s.meta['size']}: {s.n_obstacles} chokepoints, "
                     f"{s.meta['coverage'] * 100:.0f}% plateau", fontsize=8)
    fig.tight_layout()
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)


def rpp_scaling_figure(rows, path, paper_ms):
    """Planning time per mission against the number of uncertain obstacles, RPP and ours, log scale.

    ``rows``: ``n``, ``rpp_ms``, ``ours_ms`` per N; ``paper_ms``: the paper's
    ``{"rpp": ms, "lambda=3": ms}`` at 18 chokepoints, drawn hollow.
    """
    use_file_backend()
    import matplotlib.pyplot as plt

    n = np.array([r["n"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.semilogy(n, [r["rpp_ms"] for r in rows], "o-", color="#D55E00", label="RPP (2^N worlds)")
    ax.semilogy(n, [r["ours_ms"] for r in rows], "s-", color="#0072B2", label="Ours (λ = 3)")
    ax.semilogy([18], [paper_ms["rpp"]], "o", mfc="none", color="#D55E00", ms=9, label="paper, RPP")
    ax.semilogy([18], [paper_ms["lambda=3"]], "s", mfc="none", color="#0072B2", ms=9, label="paper, ours")
    ax.set_xlabel("uncertain obstacles N")
    ax.set_ylabel("planning time per mission (ms, log scale)")
    ax.set_title("Planning time vs number of uncertain obstacles (plateau map)")
    ax.set_xticks(sorted(set(n.tolist()) | {18}))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)


def terrain_routes_figure(scenario, flights, path):
    """Fig. 4: one mission preview per flight, side by side, without vantage marks.

    ``flights``: ``(label, lam, mission)`` per panel; each panel is titled
    ``"<label>: cost <cost>"`` and shows the mission's first intended route
    (dashed), its walked route (solid) and its blocked obstacles.
    """
    use_file_backend()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(flights), figsize=(9 * len(flights), 7.5), squeeze=False)
    for ax, (label, lam, m) in zip(axes[0], flights):
        plot_mission(scenario, mission=m, blocked=m.blocked, ax=ax, vantage=0, lam=lam,
                     title=f"{label}: cost {m.cost:.2f}")
    fig.tight_layout()
    save_preview(path, fig, dpi=150, min_width_px=1200)
    plt.close(fig)

#: Bar colours per λ agent of the waypoints figure; the separate legs' bars are hatched and lighter.
_TOUR_COLOURS = {"lambda1": OKABE_ITO["sky"], "lambda3": OKABE_ITO["blue"]}


def waypoints_figure(rows, path):
    """One panel per (order, map): for each waypoint count (and all tours), the relative gain of
    λ = 1 and λ = 3 over SP on the tour (solid) and on its legs flown separately (hatched).

    ``rows``: :func:`terrainnav.experiments.tours.summarize_tours` rows.
    """
    use_file_backend()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    maps = list(dict.fromkeys(r["map"] for r in rows))
    orders = list(dict.fromkeys(r["order"] for r in rows))
    fig, axes = plt.subplots(len(orders), len(maps), figsize=(4.6 * len(maps), 3.3 * len(orders)), squeeze=False)
    bars = [(k, mode) for k in _TOUR_COLOURS for mode in ("tour", "legs")]
    width = 0.8 / len(bars)
    for i, order in enumerate(orders):
        for j, name in enumerate(maps):
            ax = axes[i, j]
            rs = [r for r in rows if r["map"] == name and r["order"] == order]
            x = np.arange(len(rs))
            for b, (k, mode) in enumerate(bars):
                vals = [100 * r.get(f"gain_{k}_{mode}", math.nan) for r in rs]
                vals = [0.0 if not math.isfinite(v) else v for v in vals]
                ax.bar(x + (b - (len(bars) - 1) / 2) * width, vals, width, color=_TOUR_COLOURS[k],
                       alpha=1.0 if mode == "tour" else 0.55, hatch=None if mode == "tour" else "///",
                       edgecolor="black", lw=0.6)
            ax.axhline(0, color="black", lw=0.8)
            ax.set_xticks(x, [f"{r['n_waypoints']}\n({r['n_runs']} runs)" for r in rs], fontsize=8)
            ax.set_title(f"{name}, {order} order", fontsize=10)
            ax.set_ylabel("gain over SP (%)", fontsize=9)
            ax.tick_params(axis="y", labelsize=8)
            ax.set_xlabel("waypoints", fontsize=9)
    what = {"tour": "one tour (memory kept)", "legs": "legs flown separately"}
    handles = [Patch(facecolor=_TOUR_COLOURS[k], alpha=1.0 if mode == "tour" else 0.55,
                     hatch=None if mode == "tour" else "///", edgecolor="black",
                     label=f"λ = {k[len('lambda'):]}, {what[mode]}") for k, mode in bars]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle("Relative gain of λ over SP: tours against the same legs flown one by one", fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)


def baselines_figure(rows, path):
    """Expected cost and its 95 % interval per agent, one panel per map (the baselines experiment's rows).

    ``rows``: ``map``, ``label``, ``mean``, ``ci_lo``, ``ci_hi`` (rows without
    ``mean`` are skipped); the optimal agent's cost, where present, is a
    dashed line across its panel.
    """
    use_file_backend()
    import matplotlib.pyplot as plt

    maps = list(dict.fromkeys(r["map"] for r in rows if "mean" in r))
    fig, axes = plt.subplots(1, max(len(maps), 1), figsize=(3.6 * max(len(maps), 1), 4.2), squeeze=False)
    for ax, name in zip(axes[0], maps):
        mine = [r for r in rows if r["map"] == name and "mean" in r]
        y = np.arange(len(mine))[::-1]
        mean = np.array([r["mean"] for r in mine], dtype=float)
        lo = np.array([r["ci_lo"] for r in mine], dtype=float)
        hi = np.array([r["ci_hi"] for r in mine], dtype=float)
        lo = np.where(np.isfinite(lo), lo, mean)
        hi = np.where(np.isfinite(hi), hi, mean)
        colours = ["#000000" if r["agent"] == "optimal" else "#0072B2" if r["agent"].startswith("lambda")
                   else "#D55E00" if r["agent"].startswith("sp") else "#009E73" for r in mine]
        ax.errorbar(mean, y, xerr=[mean - lo, hi - mean], fmt="none", ecolor="#777777", capsize=3)
        ax.scatter(mean, y, c=colours, zorder=3)
        for r in mine:
            if r["agent"] == "optimal":
                ax.axvline(r["mean"], color="#000000", ls="--", lw=0.8)
        ax.set_yticks(y)
        ax.set_yticklabels([r["label"] for r in mine], fontsize=8)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("expected cost (95 % CI)")
        ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    save_preview(path, fig, dpi=150, min_width_px=900)
    plt.close(fig)
