"""Table III and Fig. 4: SP against lambda = 1 and lambda = 3 on natural terrain (paper §V-C).

Full run: the default DEM (``data/jacksboro.tif``) at 64 x 64, three automatic
oval obstacles, p in {0, 0.2, 0.4, 0.6, 0.8}, 100 realisations per p.
``--quick``: the same DEM at 20 x 20 with small ovals and a 10-cell
visibility range, 2 realisations per p.  SP runs under both tie rules (``sp`` and
``sp:ties=random``), and the table gives each λ's gain over both.

Fig. 4 (``routes.png``): the realisation with every obstacle present; for SP
and lambda = 3, the first intended route (dashed) and the walked route (solid).
"""

from __future__ import annotations

from .. import plot
from ..seeds import derived_seed, stream
from .output import Clock, prepare_out_dir, write_run_json, write_table, write_trials
from .sweep import agent_label, p_sweep, p_sweep_columns
from .units import agent_objects, environment_scenario

#: SP under random tie-breaks comes last, so the other agents keep their work units' seeds.
AGENTS = ("sp", "lambda=1", "lambda=3", "sp:ties=random")
#: The agents of Fig. 4.
FIGURE_AGENTS = ("sp", "lambda=3")
PS = (0.0, 0.2, 0.4, 0.6, 0.8)
#: The paper's Table III, per p: (mean, std) of SP, λ=1, λ=3 (Charleston, WV DEM; none for SP with
#: random ties).
PAPER = {
    0.0: ((147.62, 0.00), (150.49, 1.16), (150.80, 1.05)),
    0.2: ((153.37, 0.00), (151.31, 1.20), (151.61, 1.05)),
    0.4: ((157.41, 0.00), (152.07, 1.34), (152.40, 1.00)),
    0.6: ((159.40, 0.00), (152.76, 1.56), (153.19, 0.89)),
    0.8: ((159.01, 0.00), (153.38, 1.87), (153.97, 0.73)),
}
FULL = {"size": 64, "max_range": 30.0}
QUICK = {"size": 20, "max_range": 10.0}



def run(out_dir, *, quick=False, seed=0, jobs=1, progress=True, dask=None, preset="paper",
        trials=None, ps=PS, dem=None, size=None, chunk=25, **options) -> dict:
    """Run Table III and Fig. 4 into ``out_dir``; returns the ``run.json`` dict."""
    clock = Clock()
    out = prepare_out_dir(out_dir)
    trials = (2 if quick else 100) if trials is None else int(trials)
    env = dict(QUICK if quick else FULL)
    if size is not None:
        env["size"] = int(size)
    if dem is not None:
        env["dem"] = str(dem)
    rows, records = p_sweep("terrain", env, ps, AGENTS, PAPER, trials=trials, seed=seed, preset=preset,
                            jobs=jobs, dask=dask, progress=progress, chunk=chunk, desc="terrain")
    write_trials(out, records)
    cols = p_sweep_columns(AGENTS, n_paper=3)
    scen = environment_scenario("terrain", {**env, "p": float(max(ps) if len(ps) else 0.5)})
    ov = "; ".join(f"{o.meta.get('role')} at {tuple(o.meta['center_rc'])} radii {tuple(o.meta['radii'])}"
                   for o in scen.obstacles)
    write_table(out, rows, cols,
                title=f"Table III — natural terrain ({scen.meta['dem']}, {env['size']}x{env['size']}), "
                      f"{trials} realisations per p (preset {preset})",
                notes=[f"Obstacles: {ov}.",
                       "Means and stds over the connected runs (Num. Runs, the same for every agent)."])
    flights = figure_flights(scen, seed=seed, preset=preset)
    plot.terrain_routes_figure(scen, [(agent_label(a.name), getattr(a, "lam", 0.0), m) for a, m in flights],
                               out / "routes.png")
    return write_run_json(out, "terrain", seed=seed, quick=quick, clock=clock,
                          options={"trials": trials, "ps": list(ps), "preset": preset, "jobs": jobs,
                                   "dask": dask, **env, **options},
                          extra={"obstacles": [o.meta for o in scen.obstacles], "figure": figure_info(flights)})


def figure_flights(scenario, *, seed=0, preset="paper", agents=FIGURE_AGENTS) -> list:
    """Fig. 4's missions: each of ``agents`` flown with every obstacle blocked.

    Returns ``(agent, mission)`` pairs.  Every agent's generator is
    ``stream(derived_seed(seed, 99))``, a stream of its own, apart from the table's trials.
    """
    from ..mission import run_mission

    blocked = tuple(range(scenario.n_obstacles))
    out = []
    for agent in agent_objects(list(agents), scenario, preset):
        out.append((agent, run_mission(scenario, blocked, agent, stream(derived_seed(seed, 99)))))
    return out


def figure_info(flights) -> dict:
    """``run.json``'s account of Fig. 4: the realisation, and each agent's cost, replans and arrival."""
    info = {"blocked": list(flights[0][1].blocked) if flights else []}
    for agent, m in flights:
        info[agent.name] = {"cost": float(m.cost), "replans": int(m.replans), "reached": bool(m.reached)}
    return info
