"""Benchmark: planning time per mission of every agent on the plateau map.

The same connected realisations (p = 0.5) flown by each agent, one after the
other in this process, after one warm-up mission each (numba compilation and
per-scenario caches are not counted).  Planning time is ``Mission.plan_ms``
(begin + plan + needs_replan); the realised cost is printed beside it.  RPP
is flown on fewer realisations on 18 chokepoints (2^18 worlds: seconds per
mission); the optimal agent only where this installation has it, and only on
6 chokepoints.

    python benchmarks/bench_baselines.py [--trials 40] [--chokepoints 18] [--quick]

``--quick`` is ``--trials 4 --chokepoints 6``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrainnav.envs import plateau_map  # noqa: E402
from terrainnav.mission import run_mission  # noqa: E402
from terrainnav.planning.agents import make_agent  # noqa: E402
from terrainnav.seeds import agent_rng, realization_rng  # noqa: E402

AGENTS = ("sp", "sp:ties=random", "lambda=1", "lambda=3", "lambda=3:ties=random", "rpp", "hop", "oro", "optimal")


def connected(s, trials, seed):
    from terrainnav.planning.sampling import shortest_path

    out, t = [], 0
    while len(out) < trials:
        real = s.draw_realization(realization_rng(seed, t))
        t += 1
        if shortest_path(s.graph, s.start, s.goal, open_mask=~s.blocked_mask(real))[0] is not None:
            out.append(real)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--chokepoints", type=int, default=18)
    ap.add_argument("--rpp-trials", type=int, default=None, help="RPP's realisations (default: 4 at 18, else --trials)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.trials, args.chokepoints = 4, 6
    s = plateau_map(p=0.5, n_chokepoints=args.chokepoints)
    reals = connected(s, args.trials, args.seed)
    print(f"plateau map, {args.chokepoints} chokepoints, p = 0.5, {len(reals)} connected realisations "
          f"(seed {args.seed})")
    print(f"{'agent':<22} {'missions':>8} {'plan ms/mission':>16} {'median':>9} {'mean cost':>10}")
    for spec in AGENTS:
        if spec == "optimal" and (importlib.util.find_spec("terrainnav.planning.optimal") is None
                                  or args.chokepoints > 6):
            print(f"{spec:<22} not run ({'6 chokepoints only' if args.chokepoints > 6 else 'not installed'})")
            continue
        n = len(reals)
        if spec == "rpp" and args.chokepoints >= 16:
            n = min(n, args.rpp_trials or 4)
        agent = make_agent(spec, s)
        run_mission(s, reals[0], agent, agent_rng(args.seed, 10 ** 6, spec))   # warm-up
        ms, cost = [], []
        t0 = time.perf_counter()
        for t, real in enumerate(reals[:n]):
            m = run_mission(s, real, agent, agent_rng(args.seed, t, spec))
            ms.append(m.plan_ms)
            cost.append(m.cost)
        wall = time.perf_counter() - t0
        print(f"{spec:<22} {n:>8} {np.mean(ms):>16.2f} {np.median(ms):>9.2f} {np.mean(cost):>10.2f}"
              f"   ({wall:.1f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
