"""Benchmark: the Bayes-optimal policy (``optimal``) against the number of obstacles.

1. **Build.**  The plateau map (12 x 12) keeping only 6, 8, 10, 12 of its
   chokepoints (the ones of highest edge utility, ``plateau(n_chokepoints=k)``),
   and a 64 x 64 plateau map (7 x 7 plateaus of 8 x 8 cells, two entries each)
   with 6 ... 12 (and, with ``--terrain``, the 64 x 64 natural-terrain map
   with 4, 6, 8 small ovals along its shortest path): build time (discover and solve passes), knowledge states,
   (state, entry) values, the table's bytes and the growth of the process's
   peak resident memory while building (each size in a fresh child process,
   after the kernels are compiled), and the growth factor per obstacle.
2. **Missions.**  Planning time per mission (``Mission.plan_ms``) on
   connected realisations, with the table built beforehand (``make_agent``
   builds it; its time is the build time above), and the realised cost
   against the table's expected cost.

    python benchmarks/bench_optimal.py [--sizes 6,8,10,12] [--trials 32] [--no-64] [--terrain 4,6,8] [--quick]

``--quick`` is ``--sizes 6,8 --trials 4 --no-64``.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrainnav.envs.plateau import build_plateau_scenario, plateau, utility_chokepoints  # noqa: E402
from terrainnav.mission import run_mission  # noqa: E402
from terrainnav.planning.agents import make_agent  # noqa: E402


def plateau64(k, p=0.5):
    """A 64 x 64 plateau map: 7 x 7 plateaus of 8 x 8 cells between 1-cell corridors, ``k`` chokepoints."""
    labels = -np.ones((64, 64), dtype=np.int64)
    entries = []
    for i in range(7):
        for j in range(7):
            r0, c0 = 1 + 9 * i, 1 + 9 * j
            labels[r0:r0 + 8, c0:c0 + 8] = 7 * i + j
            entries += [((r0, c0 + 3), (r0 - 1, c0 + 3)), ((r0 + 4, c0 + 7), (r0 + 4, c0 + 8))]
    base = build_plateau_scenario(labels, entries, p=p, name="plateau64")
    choke, _ = utility_chokepoints(base, k, rng=np.random.default_rng(0))
    return build_plateau_scenario(labels, entries, chokepoints=choke, p=p, name="plateau64")


def terrain64(k, p=0.5):
    """The 64 x 64 natural-terrain map (gate visibility, 30 cells) with ``k`` small ovals spread
    evenly along the unblocked shortest path, so that every obstacle matters."""
    from terrainnav.envs.terrain import natural_terrain
    from terrainnav.obstacles import oval_obstacles
    from terrainnav.planning.sampling import shortest_path

    base = natural_terrain(obstacles=[])
    path, _ = shortest_path(base.graph, base.start, base.goal)
    rc = base.graph.node_rc[path[np.linspace(4, len(path) - 5, k).astype(int)]]
    ovals = [{"center_rc": [int(r), int(c)], "radii": [1.5, 1.5]} for r, c in rc]
    obs = oval_obstacles(base.graph, ovals, p, base.start, base.goal, skip_unusable=True)
    return type(base)(base.graph, base.visibility, base.start, base.goal, tuple(obs), base.terrain, "terrain64")


def scenario(kind, k):
    if kind == "plateau":
        return plateau(n_chokepoints=k)
    return {"plateau64": plateau64, "terrain64": terrain64}[kind](k)


def child(kind, k):
    """Build one table here (kernels compiled first) and print its figures as JSON."""
    make_agent("optimal", plateau(n_chokepoints=3))
    s = scenario(kind, k)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    agent = make_agent("optimal", s)
    ms = (time.perf_counter() - t0) * 1e3
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = agent.table
    print(json.dumps({"k": k, "build_ms": ms, "discover_ms": t.discover_ms, "solve_ms": t.solve_ms,
                      "states": t.n_states, "entries": t.n_entries, "worlds": t.n_worlds, "bytes": t.nbytes,
                      "rss_mb": (rss1 - rss0) / 1e3, "expected": agent.expected_cost}))


def build_rows(kind, sizes):
    rows = []
    for k in sizes:
        out = subprocess.run([sys.executable, __file__, "--child", f"{kind}:{k}"], capture_output=True, text=True,
                             check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return rows


def print_build(kind, rows):
    print(f"\n{kind}: build against the number of obstacles (p = 0.5)")
    print(f"{'N':>3} {'build ms':>10} {'discover':>9} {'solve':>9} {'states':>9} {'entries':>10} "
          f"{'table MB':>9} {'peak+ MB':>9} {'E[cost]':>8}")
    for r in rows:
        print(f"{r['k']:3d} {r['build_ms']:10.1f} {r['discover_ms']:9.1f} {r['solve_ms']:9.1f} {r['states']:9,d} "
              f"{r['entries']:10,d} {r['bytes'] / 1e6:9.2f} {r['rss_mb']:9.1f} {r['expected']:8.3f}")
    for a, b in zip(rows, rows[1:]):
        step = b["k"] - a["k"]
        print(f"growth per obstacle {a['k']}->{b['k']}: time x{(b['build_ms'] / a['build_ms']) ** (1 / step):.2f}, "
              f"states x{(b['states'] / a['states']) ** (1 / step):.2f}")
    if len(rows) > 2:
        a, b = rows[0], rows[-1]
        step = b["k"] - a["k"]
        print(f"growth per obstacle {a['k']}->{b['k']} overall: time x{(b['build_ms'] / a['build_ms']) ** (1 / step):.2f}, "
              f"states x{(b['states'] / a['states']) ** (1 / step):.2f}, "
              f"memory x{(b['bytes'] / a['bytes']) ** (1 / step):.2f}")


def missions(kind, k, trials, seed):
    from scipy.sparse.csgraph import dijkstra

    s = scenario(kind, k)
    agent = make_agent("optimal", s)
    rng = np.random.default_rng(seed)
    run_mission(s, (), agent, np.random.default_rng(0))          # the kernels' first call, not timed
    ms, cost = [], []
    while len(ms) < trials:
        b = s.draw_realization(rng)
        if not math.isfinite(dijkstra(s.graph.to_scipy(~s.blocked_mask(b)), indices=s.start)[s.goal]):
            continue
        m = run_mission(s, b, agent, np.random.default_rng(0))
        assert m.reached
        ms.append(m.plan_ms)
        cost.append(m.cost)
    print(f"{kind} N={k}: {trials} connected realisations, plan_ms per mission mean {np.mean(ms):.2f} "
          f"(min {np.min(ms):.2f}, max {np.max(ms):.2f}); mean cost {np.mean(cost):.3f} "
          f"vs expected {agent.expected_cost:.3f}; build {agent.table.build_ms:.0f} ms once")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="6,8,10,12", help="numbers of chokepoints")
    ap.add_argument("--trials", type=int, default=32, help="missions per size for the planning time")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-64", action="store_true", help="skip the 64 x 64 map")
    ap.add_argument("--terrain", default="", help="ovals on the 64 x 64 terrain map, e.g. 4,6,8 (slow: gate visibility)")
    ap.add_argument("--quick", action="store_true", help="--sizes 6,8 --trials 4 --no-64")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        kind, k = a.child.split(":")
        child(kind, int(k))
        return 0
    if a.quick:
        a.sizes, a.trials, a.no_64 = "6,8", 4, True
    sizes = [int(x) for x in a.sizes.split(",")]
    kinds = ["plateau"] + ([] if a.no_64 else ["plateau64"])
    for kind in kinds:
        s = scenario(kind, sizes[0])
        print(f"\n{kind}: {s.graph.n_nodes} nodes, {s.graph.n_edges} edges")
        print_build(kind, build_rows(kind, sizes))
    if a.terrain:
        print_build("terrain64", build_rows("terrain64", [int(x) for x in a.terrain.split(",")]))
    print("\nmissions (table built beforehand):")
    for kind in kinds:
        for k in sizes:
            missions(kind, k, a.trials, a.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
