"""Table IV: SP and lambda in {0, 3, 10} on the plateau map for p = 0 .. 0.5 (paper §V-D).

SP runs under both tie rules (``sp`` and ``sp:ties=random``), and the table
gives each λ's gain over both.

Full run: 1000 trials per p.  ``--quick``: 4 trials per p.
"""

from __future__ import annotations

from .output import Clock, prepare_out_dir, write_run_json, write_table, write_trials
from .sweep import p_sweep, p_sweep_columns

#: SP under random tie-breaks comes last, so the other agents keep their work units' seeds.
AGENTS = ("sp", "lambda=0", "lambda=3", "lambda=10", "sp:ties=random")
PS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
#: The paper's Table IV, per p: (mean, std) of SP, λ=0, λ=3, λ=10 (none for SP with random ties).
PAPER = {
    0.0: ((22.00, 0.00), (22.00, 0.00), (22.00, 0.00), (22.00, 0.00)),
    0.1: ((30.10, 10.4), (30.10, 10.4), (29.98, 10.1), (30.51, 10.3)),
    0.2: ((35.35, 11.7), (35.35, 11.7), (34.77, 10.5), (34.85, 10.4)),
    0.3: ((39.20, 12.1), (39.20, 12.1), (37.62, 9.77), (37.63, 9.49)),
    0.4: ((42.46, 11.8), (42.46, 11.8), (39.71, 8.68), (39.63, 8.40)),
    0.5: ((45.11, 10.7), (45.11, 10.7), (40.98, 6.68), (40.93, 6.48)),
}


def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, ps=PS, n_chokepoints=18, chunk=100, **options) -> dict:
    """Run Table IV into ``out_dir``; returns the ``run.json`` dict."""
    clock = Clock()
    out = prepare_out_dir(out_dir)
    trials = (4 if quick else 1000) if trials is None else int(trials)
    rows, records = p_sweep("plateau", {"n_chokepoints": int(n_chokepoints)}, ps, AGENTS, PAPER,
                            trials=trials, seed=seed, preset=preset, jobs=jobs, dask=dask,
                            progress=progress, chunk=chunk, desc="ablation")
    write_trials(out, records)
    cols = p_sweep_columns(AGENTS, n_paper=4)
    write_table(out, rows, cols,
                title=f"Table IV — plateau map, {n_chokepoints} chokepoints, {trials} trials per p "
                      f"(preset {preset})",
                notes=["Means and stds over the connected runs (Num. Runs, the same for every agent)."])
    return write_run_json(out, "ablation", seed=seed, quick=quick, clock=clock,
                          options={"trials": trials, "ps": list(ps), "n_chokepoints": n_chokepoints,
                                   "preset": preset, "jobs": jobs, "dask": dask, **options})
