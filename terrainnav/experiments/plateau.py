"""Table I: SP, RPP and lambda = 3 on the plateau map at p = 0.5 (paper §V-A).

SP runs under both tie rules (``sp`` and ``sp:ties=random``), and λ = 3's row
gives its gain over both.

Full run: 128 seeds (realisations).  ``--quick``: 6 realisations on a map with
only 6 chokepoints (so RPP's 2^N worlds stay small).
"""

from __future__ import annotations

from .. import plot
from ..pool import run_units
from ..records import summarize
from ..seeds import derived_seed
from .output import (SP_BASELINES, Clock, fmt, fmt_pct, gain_pct, prepare_out_dir, run_counts, write_run_json,
                     write_table, write_trials)
from .units import draw_block, environment_scenario, simulate_unit

#: The agents, in the order their work units are seeded (SP under random tie-breaks last, so
#: the others keep their seeds); the table lists them in :data:`ROWS` order.
AGENTS = ("sp", "rpp", "lambda=3", "sp:ties=random")
ROWS = ("sp", "sp:ties=random", "rpp", "lambda=3")
LABELS = {"sp": "SP", "sp:ties=random": "SP (random ties)", "rpp": "RPP", "lambda=3": "Ours (λ = 3)"}
#: The paper's Table I: mean, std, runtime (ms) (its SP broke ties one fixed way).
PAPER = {"sp": (43.75, 16.05, 2.5), "sp:ties=random": (None, None, None), "rpp": (34.00, 0.00, 11083),
         "lambda=3": (36.00, 6.00, 94.2)}

#: Table key of a gain over each SP.
GAIN_KEYS = {"sp": "gain_sp", "sp:ties=random": "gain_sp_random"}


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, p=0.5, n_chokepoints=None, chunk=16, agents=None, **options) -> dict:
    """Run Table I into ``out_dir``; returns the ``run.json`` dict.

    RPP does not read the method preset, so under ``preset="code"`` it is not
    run again unless ``agents`` names it (its row says so).
    """
    clock = Clock()
    out = prepare_out_dir(out_dir)
    trials = (6 if quick else 128) if trials is None else int(trials)
    n_chokepoints = (6 if quick else 18) if n_chokepoints is None else int(n_chokepoints)
    if agents is None:
        agents = [a for a in AGENTS if a != "rpp" or preset == "paper"]
    agents = list(agents)
    spec = ("plateau", {"p": float(p), "n_chokepoints": n_chokepoints})
    scenario = environment_scenario(*spec)
    real = draw_block(scenario, trials, seed, 0)
    units = []
    for ai, agent in enumerate(agents):
        for k in range(0, trials, chunk):
            units.append({"scenario": spec, "agents": [agent], "realizations": real[k:k + chunk],
                          "seed": derived_seed(seed, 1, ai, k), "trial0": k, "preset": preset,
                          "extra": {"p": float(p), "map": "plateau"}})
    parts = run_units(simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc="plateau")
    records = sorted((r for part in parts for r in part), key=lambda r: (r.trial, agents.index(r.agent)))
    write_trials(out, records)
    summary = {row["agent"]: row for row in summarize(records)}
    rows = []
    for agent in ROWS:
        s = summary.get(agent)
        pm, ps, pt = PAPER[agent]
        row = {"agent": agent, "label": LABELS[agent], "paper_mean": pm, "paper_std": ps, "paper_ms": pt}
        if s is None:
            row["note"] = ("not run: RPP does not depend on the preset (see the paper-preset run)"
                           if preset != "paper" else "not run")
        else:
            row.update(mean=s["mean"], std=s["std"], runtime_ms=s["mean_plan_ms"], **run_counts(s))
            if agent.startswith("lambda="):
                for base in SP_BASELINES:
                    b = summary.get(base)
                    row[GAIN_KEYS[base]] = gain_pct(b["mean"] if b else None, s["mean"])
        rows.append(row)
    cols = [("label", "Agent", str), ("mean", "Mean μ", fmt), ("std", "Std Dev σ", fmt),
            ("runtime_ms", "Runtime (ms)", lambda x: fmt(x, 1)),
            ("gain_sp", "gain vs SP", fmt_pct), ("gain_sp_random", "gain vs SP (random ties)", fmt_pct),
            ("n_runs", "Num. Runs", str),
            ("paper_mean", "paper μ", fmt), ("paper_std", "paper σ", fmt),
            ("paper_ms", "paper ms", lambda x: fmt(x, 1)), ("note", "Note", str)]
    write_table(out, rows, cols, title=f"Table I — plateau map, p = {p:g}, {trials} seeds (preset {preset})",
                notes=[f"{n_chokepoints} chokepoints; runtime is the mean planning time per mission. "
                       "Means and stds are over the connected runs (Num. Runs). A gain is "
                       "(SP − agent) / SP of the mean costs, against SP under each tie rule."])
    plot.plateau_map_figure(scenario, out / "plateau_map.png")
    return write_run_json(out, "plateau", seed=seed, quick=quick, clock=clock,
                          options={"trials": trials, "p": p, "n_chokepoints": n_chokepoints,
                                   "preset": preset, "jobs": jobs, "dask": dask, "agents": agents,
                                   **options})
