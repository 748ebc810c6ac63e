"""How much the SP baseline's tie rule moves a comparison: SP under three tie rules against lambda = 3.

On the plateau map (18 chokepoints, p = 0.5) and the realisations Table I
flies (``terrainnav experiment plateau``, seed 0), this flies

- ``sp`` (ties=index, terrainnav's searches), ``sp:ties=random`` (uniform
  among the equal-cost shortest paths) and an SP agent whose every plan is
  ``networkx.dijkstra_path`` on the known graph (NetworkX's tie rule);
- ``lambda=3`` and ``lambda=3:ties=random``;

and prints each agent's mean over the connected realisations with its 95 %
interval, how many SP walks differ between the rules, and the gain of
lambda = 3 against each SP.

    python benchmarks/ties_study.py [--trials 128] [--quick]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import networkx as nx
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrainnav.experiments.units import draw_block, environment_scenario  # noqa: E402
from terrainnav.planning.base import Agent, Plan  # noqa: E402
from terrainnav.simulate import simulate  # noqa: E402
from terrainnav.tuning.statistics import mean_ci  # noqa: E402


class NetworkXSP(Agent):
    """SP whose plans are ``networkx.dijkstra_path`` on the known graph (NetworkX breaks the ties)."""

    name = "sp:networkx"

    def begin(self, scenario, rng):
        g = scenario.graph
        self._none = np.zeros(g.n_edges, dtype=bool)
        self._arcs = [(int(u), int(v), float(c), int(e)) for u, v, c, e in zip(g.tails, g.indices, g.cost, g.edge_id)]

    def interest(self):
        return self._none

    def plan(self, knowledge):
        G = nx.DiGraph()
        G.add_nodes_from(range(knowledge.scenario.graph.n_nodes))
        G.add_weighted_edges_from((u, v, c) for u, v, c, e in self._arcs if knowledge.open_mask[e])
        try:
            path = nx.dijkstra_path(G, knowledge.node, knowledge.target)
        except nx.NetworkXNoPath:
            return None
        p = np.array(path, dtype=np.int64)
        cost = knowledge.scenario.graph.path_cost(p)
        return Plan(p, cost, 0.0, -cost)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=128)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="8 realisations")
    args = ap.parse_args(argv)
    trials = 8 if args.quick else args.trials
    s = environment_scenario("plateau", {"p": 0.5, "n_chokepoints": 18})
    real = draw_block(s, trials, args.seed, 0)          # Table I's realisations
    agents = ["sp", "sp:ties=random", NetworkXSP(), "lambda=3", "lambda=3:ties=random"]
    recs = simulate(s, agents, realizations=real, seed=args.seed, keep_missions=True)
    by = {}
    for r in recs:
        if r.connected and r.reached:
            by.setdefault(r.agent, {})[r.trial] = r
    print(f"plateau map, 18 chokepoints, p = 0.5, {trials} realisations (Table I's, seed {args.seed}), "
          f"{len(by['sp'])} connected")
    means = {}
    for a, rs in by.items():
        c = np.array([r.cost for r in rs.values()])
        lo, hi = mean_ci(c)
        means[a] = c.mean()
        print(f"{a:<22} mean {c.mean():7.2f}  95 % CI [{lo:6.2f}, {hi:6.2f}]  std {c.std():5.2f}")
    for a, b in (("sp", "sp:ties=random"), ("sp", "sp:networkx"), ("sp:ties=random", "sp:networkx")):
        diff = sum(not np.array_equal(by[a][t].mission.path, by[b][t].mission.path) for t in by[a])
        print(f"walks that differ, {a} vs {b}: {diff} of {len(by[a])}")
    for lam in ("lambda=3", "lambda=3:ties=random"):
        gains = ", ".join(f"vs {sp} {100 * (means[sp] - means[lam]) / means[sp]:.1f} %"
                          for sp in ("sp", "sp:ties=random", "sp:networkx"))
        print(f"gain of {lam}: {gains}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
