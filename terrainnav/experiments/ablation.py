"""Table IV: SP and lambda in {0, 3, 10} on the plateau map for p = 0 .. 0.5 (paper §V-D).

Full run: 1000 trials per p.  ``--quick``: 4 trials per p.
"""

from __future__ import annotations

from . import common as C

AGENTS = ("sp", "lambda=0", "lambda=3", "lambda=10")
PS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
#: The paper's Table IV, per p: (mean, std) of SP, λ=0, λ=3, λ=10.
PAPER = {
    0.0: ((22.00, 0.00), (22.00, 0.00), (22.00, 0.00), (22.00, 0.00)),
    0.1: ((30.10, 10.4), (30.10, 10.4), (29.98, 10.1), (30.51, 10.3)),
    0.2: ((35.35, 11.7), (35.35, 11.7), (34.77, 10.5), (34.85, 10.4)),
    0.3: ((39.20, 12.1), (39.20, 12.1), (37.62, 9.77), (37.63, 9.49)),
    0.4: ((42.46, 11.8), (42.46, 11.8), (39.71, 8.68), (39.63, 8.40)),
    0.5: ((45.11, 10.7), (45.11, 10.7), (40.98, 6.68), (40.93, 6.48)),
}


def key(agent: str) -> str:
    """Column prefix of an agent: ``sp``, ``lambda0``, ``lambda3``..."""
    return agent.replace("=", "")


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, ps=PS, n_chokepoints=18, chunk=100, **options) -> dict:
    """Run Table IV into ``out_dir``; returns the ``run.json`` dict."""
    clock = C.Clock()
    out = C.prepare_out_dir(out_dir)
    trials = (4 if quick else 1000) if trials is None else int(trials)
    units = []
    for pi, p in enumerate(ps):
        spec = ("plateau", {"p": float(p), "n_chokepoints": int(n_chokepoints)})
        real = C.draw_realizations(C.build_scenario(*spec), trials, seed, 0, pi)
        for ai, agent in enumerate(AGENTS):
            for k in range(0, trials, chunk):
                units.append({"scenario": spec, "agents": [agent], "realizations": real[k:k + chunk],
                              "seed": C.unit_seed(seed, 1, pi, ai, k), "trial0": k, "preset": preset,
                              "extra": {"p": float(p), "map": "plateau"}})
    parts = C.run_units(C.simulate_unit, units, jobs=jobs, dask=dask, progress=progress, desc="ablation")
    records = sorted((r for part in parts for r in part),
                     key=lambda r: (r["p"], r["trial"], AGENTS.index(r["agent"])))
    C.write_trials(out, records)
    summ = {(r["p"], r["agent"]): r for r in C.summarize(records, by=("p", "agent"))}
    rows = []
    for p in ps:
        row = {"p": float(p)}
        for ai, agent in enumerate(AGENTS):
            s = summ[(float(p), agent)]
            row[f"{key(agent)}_mean"] = s["mean"]
            row[f"{key(agent)}_std"] = s["std"]
            if float(p) in PAPER:
                row[f"paper_{key(agent)}_mean"], row[f"paper_{key(agent)}_std"] = PAPER[float(p)][ai]
        row["n_runs"] = summ[(float(p), "sp")]["n_runs"]
        row["n_trials"] = summ[(float(p), "sp")]["n_trials"]
        row["n_failed"] = sum(summ[(float(p), a)]["n_failed"] for a in AGENTS)
        rows.append(row)
    cols = [("p", "p", lambda x: f"{x:g}")]
    for agent in AGENTS:
        label = "SP" if agent == "sp" else agent.replace("lambda=", "λ = ")
        cols += [(f"{key(agent)}_mean", f"{label} μ", C.fmt), (f"{key(agent)}_std", f"{label} σ", C.fmt)]
    cols += [("n_runs", "Num. Runs", str)]
    cols += [(f"paper_{key(a)}_mean", f"paper {('SP' if a == 'sp' else a.replace('lambda=', 'λ='))} μ", C.fmt)
             for a in AGENTS]
    C.write_table(out, rows, cols,
                  title=f"Table IV — plateau map, {n_chokepoints} chokepoints, {trials} trials per p "
                        f"(preset {preset})",
                  notes=["Means and stds over the connected runs (Num. Runs, the same for every agent)."])
    return C.write_run_json(out, "ablation", seed=seed, quick=quick, clock=clock,
                            options={"trials": trials, "ps": list(ps), "n_chokepoints": n_chokepoints,
                                     "preset": preset, "jobs": jobs, "dask": dask, **options})
