"""The shortest-path baseline and the paper's reward agent (Algorithm 1).

Both follow :class:`~terrainnav.planning.base.Agent`; ``run_mission`` owns
the observe / replan / step loop.

- :class:`ShortestPathAgent` follows the shortest path of the known graph
  and replans only when a blockage on it is seen.
- :class:`RewardAgent` samples a path tree ``P0`` once per mission from the
  start on the full map and turns it into the edge utility ``U`` (on a
  mission with waypoints, once per leg: a tree from the waypoint reached to
  the next stop on the known graph, or trees over every remaining leg with
  ``utility="tour"``); at every
  (re)plan it samples a fresh tree from its current node on the known graph
  and follows ``argmax lam * R_obs(P) - cost(P)`` over the tree's paths.
  ``U`` is *not* recomputed on replan (the paper computes it once, line 3 of
  Algorithm 1); ``recompute_utility=True`` re-derives it from each replan's
  tree instead.

Ties: candidates are scored in tree order (root first) and a later one wins
only when its reward is larger by more than ``1e-9 * (1 + |best|)``.  The
root is the shortest path found by the very search the SP agent uses, so at
``lam = 0`` the reward agent takes the SP agent's route at every plan and
the two missions are identical, trial by trial.

Both take ``ties="index"`` (the searches' fixed rule) or ``"random"``
(each search draws its path uniformly among the equal-cost shortest paths;
see :mod:`terrainnav.planning.sampling`).  Under ``"random"`` the agent's
first draw in ``begin`` seeds a tie stream of its own, and every plan draws
one seed from it: the SP agent's plan uses it for its path, the reward
agent's tree for its records (the root's draw is the SP agent's), while the
reward agent's centres and ``P0`` keep coming from the mission's generator.
So with the same generator the two agents at ``lam = 0`` still walk the same
missions under either rule.
"""

from __future__ import annotations

import numbers
import time

import numpy as np

from ..errors import InvalidParameterError
from ..units import obstacle_hops, parse_length
from .base import Agent, Knowledge, Plan
from .sampling import check_sampling_params, check_ties, draw_seed, short_diverse_paths, shortest_path
from .utility import PRESETS, UtilityView, check_lambda, edge_utility

#: Relative margin a later candidate needs to beat an earlier one.
TIE_RTOL = 1e-9
#: How a reward agent's utility covers a mission with waypoints (``RewardAgent(utility=...)``).
UTILITY_MODES = ("leg", "tour")


class ShortestPathAgent(Agent):
    """Follow the known graph's shortest path; replan when it is seen blocked.

    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2], [0, 2]], [1.0, 1.0, 5.0])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 2)
    >>> a = ShortestPathAgent(); a.begin(s, np.random.default_rng(0))
    >>> a.plan(Knowledge(s, 0, np.ones(3, bool), np.zeros(3, bool))).path.tolist()
    [0, 1, 2]

    ``ties="random"`` draws each plan's path uniformly among the equal-cost
    shortest paths (module docstring).
    """

    name = "sp"
    _none = None

    def __init__(self, ties="index"):
        self.ties = check_ties(ties)
        self._tie_rng = None

    def interest(self):
        """No edge beyond those that may be blocked (``None`` before :meth:`begin`)."""
        return self._none

    def begin(self, scenario, rng: np.random.Generator) -> None:
        self._none = np.zeros(scenario.graph.n_edges, dtype=bool)
        self._tie_rng = tie_stream(rng) if self.ties == "random" else None

    def plan(self, knowledge: Knowledge) -> Plan | None:
        s = knowledge.scenario
        seed = draw_seed(self._tie_rng) if self.ties == "random" else None
        path, cost = shortest_path(s.graph, knowledge.node, knowledge.target, open_mask=knowledge.open_mask,
                                   ties=self.ties, seed=seed)
        if path is None:
            return None
        return Plan(path, cost, 0.0, -cost)


def tie_stream(rng) -> np.random.Generator:
    """The tie-break stream of an agent under ``ties="random"``: seeded by one draw from ``rng``."""
    return np.random.default_rng(draw_seed(rng))


class RewardAgent(Agent):
    """The paper's online path-reward maximiser (Algorithm 1).

    Parameters
    ----------
    lam : float
        Weight of the observation reward, finite and >= 0 (0 gives the SP agent).
    n, r : int, default 4, 4
        Tree branching and depth, as in the paper.
    m : int, str or None, default None
        Virtual-obstacle radius: hops (the paper's ``m = 1``), metres as
        ``"300m"``, or None for ``max(H, W) / 64`` hops (1 on the paper's
        64 x 64 maps), so that a finer map of the same area samples trees
        as diverse (:func:`terrainnav.units.default_obstacle_hops`).
    preset : {"paper", "code"}, optional
        ``"paper"`` (default choices) or ``"code"``: the authors' code's
        ``obstacle="touching"``, ``keep_duplicates=False``, ``normalization="code"``.
        Explicit keywords below override the preset.
    obstacle, keep_duplicates, normalization :
        See :func:`~terrainnav.planning.sampling.short_diverse_paths` and
        :func:`~terrainnav.planning.utility.edge_utility`.
    recompute_utility : bool, default False
        Re-derive ``U`` from every replan's tree (the paper computes it once).
    utility : {"leg", "tour"}, default "leg"
        On a mission with waypoints: ``"leg"`` (the paper's method per leg) derives
        ``U`` at the start of each leg from one tree, from the agent's node to the
        leg's target on the known graph; ``"tour"`` samples a tree for every
        remaining leg (from the node to the next stop, then stop to stop) and sums
        their utilities.  Each tree's ``U`` is normalised as for a single mission
        (in ``[0, 1]`` with ``normalization="paper"``) and the sum is not divided
        by the number of legs: an edge is worth its utility once for each
        remaining leg whose tree uses it, so ``U`` may reach that number.
        Without waypoints both are the paper's single tree.
    heuristic : bool, default True
        A* for the tree's children (False: plain Dijkstra; same paths' costs).
    max_paths : int, default 100_000
        Tree-size limit (see ``short_diverse_paths``).
    ties : {"index", "random"}, default "index"
        How the tree's searches pick among equal-cost shortest paths.
    name : str, optional
        Name in trials CSV (default ``"lambda=<lam>"``).

    Attributes (after a mission)
    ----------------------------
    utility : ndarray of float64, shape (n_edges,)
        ``U(e)`` of the current mission.
    """

    def __init__(self, lam, n=4, r=4, m=None, *, preset=None, obstacle=None, keep_duplicates=None,
                 normalization=None, recompute_utility=False, utility="leg", heuristic=True, max_paths=100_000,
                 ties="index", name=None):
        self.lam = check_lambda(lam)
        self.ties = check_ties(ties)
        if utility not in UTILITY_MODES:
            raise InvalidParameterError(f"utility must be one of {UTILITY_MODES}, got {utility!r}")
        #: How ``U`` covers a mission with waypoints: ``"leg"`` or ``"tour"``.
        self.utility_mode = utility
        if preset is not None and preset not in PRESETS:
            raise InvalidParameterError(f"preset must be one of {sorted(PRESETS)}, got {preset!r}")
        opts = dict(PRESETS[preset or "paper"])
        for key, val in (("obstacle", obstacle), ("keep_duplicates", keep_duplicates),
                         ("normalization", normalization)):
            if val is not None:
                opts[key] = val
        if opts["normalization"] not in ("paper", "code"):
            raise InvalidParameterError(f"normalization must be 'paper' or 'code', got {opts['normalization']!r}")
        if isinstance(m, numbers.Real) or m is None:
            check_sampling_params(n, r, 0 if m is None else m, opts["obstacle"], max_paths)
        else:
            parse_length(m, "m (obstacle radius)")
        self.n, self.r, _, _ = check_sampling_params(n, r, 0, opts["obstacle"], max_paths)
        #: The obstacle radius as given: hops, "NNNm" (metres) or None (scaled to the map).
        self.m = m
        #: The radius in hops on the current mission's map.
        self.hops = None
        self.obstacle = opts["obstacle"]
        self.keep_duplicates = bool(opts["keep_duplicates"])
        self.normalization = opts["normalization"]
        self.recompute_utility = bool(recompute_utility)
        self.heuristic = bool(heuristic)
        self.max_paths = int(max_paths)
        self.name = name or f"lambda={self.lam:g}"
        self.utility = None
        #: Where this mission's planning time went: trees sampled, ms in sampling,
        #: ms in observation rewards (including the visibility queries they make).
        self.timings = {"trees": 0, "trees_ms": 0.0, "rewards_ms": 0.0}
        self._view = None
        self._rng = None
        self._tie_rng = None

    def __repr__(self):
        return (f"RewardAgent(lam={self.lam:g}, n={self.n}, r={self.r}, m={self.m}, obstacle={self.obstacle!r}, "
                f"keep_duplicates={self.keep_duplicates}, normalization={self.normalization!r}, "
                f"ties={self.ties!r})")

    def _tree(self, graph, start, goal, open_mask, tie_seed=None):
        t0 = time.perf_counter()
        try:
            return self._sample(graph, start, goal, open_mask, tie_seed)
        finally:
            self.timings["trees_ms"] += (time.perf_counter() - t0) * 1e3
            self.timings["trees"] += 1

    def _sample(self, graph, start, goal, open_mask, tie_seed=None):
        return short_diverse_paths(graph, start, goal, n=self.n, r=self.r, m=self.hops, rng=self._rng,
                                   obstacle=self.obstacle, keep_duplicates=self.keep_duplicates,
                                   open_mask=open_mask, max_paths=self.max_paths, heuristic=self.heuristic,
                                   ties=self.ties, tie_seed=tie_seed)

    def begin(self, scenario, rng: np.random.Generator) -> None:
        """Sample ``P0`` from the start on the full map and set ``U`` (Algorithm 1, lines 1-3);
        with waypoints, ``P0`` runs to the first waypoint (or, ``utility="tour"``, one tree per leg)."""
        self._rng = rng
        self._tie_rng = tie_stream(rng) if self.ties == "random" else None
        self.hops = obstacle_hops(self.m, scenario.graph, scenario.terrain)
        self.timings = {"trees": 0, "trees_ms": 0.0, "rewards_ms": 0.0}
        self._set_utility(scenario, scenario.stops, None)

    def begin_leg(self, knowledge: Knowledge) -> None:
        """A new leg: ``U`` from a tree from the waypoint reached to the next stop on the known
        graph (``utility="tour"``: trees over every remaining leg, summed)."""
        s = knowledge.scenario
        self._set_utility(s, (knowledge.node, *s.stops[knowledge.leg + 1:]), knowledge.open_mask)

    def _set_utility(self, scenario, stops, open_mask):
        """``U`` of the tree from ``stops[0]`` to ``stops[1]``, or with ``utility="tour"`` the sum of
        the trees' utilities over every consecutive pair of ``stops``."""
        pairs = list(zip(stops[:-1], stops[1:]))
        if self.utility_mode == "leg":
            pairs = pairs[:1]
        u = np.zeros(scenario.graph.n_edges)
        for a, b in pairs:
            u += edge_utility(self._tree(scenario.graph, a, b, open_mask), normalization=self.normalization)
        self.utility = u                                  # zeros for empty trees
        self._view = UtilityView(scenario.visibility, self.utility)

    def interest(self):
        """The edges of positive utility (every edge when ``U`` is re-derived at each plan)."""
        return None if self.recompute_utility else self._view.keep

    def plan(self, knowledge: Knowledge) -> Plan | None:
        """``argmax R(P)`` over a fresh tree from the current node on the known graph."""
        s = knowledge.scenario
        tie_seed = draw_seed(self._tie_rng) if self.ties == "random" else None
        tree = self._tree(s.graph, knowledge.node, knowledge.target, knowledge.open_mask, tie_seed)
        if not tree:
            return None
        if self.recompute_utility:
            self.utility = edge_utility(tree, normalization=self.normalization)
            self._view = UtilityView(s.visibility, self.utility)
        counted = tree.counted()
        idx = np.flatnonzero(counted)
        lengths = np.diff(tree.ptr)
        ptr = np.zeros(len(idx) + 1, dtype=np.int64)
        np.cumsum(lengths[idx], out=ptr[1:])
        nodes = tree.nodes[np.repeat(counted, lengths)]
        if self.lam > 0:
            t0 = time.perf_counter()
            obs = self._view.rewards(ptr, nodes, knowledge.observed)
            self.timings["rewards_ms"] += (time.perf_counter() - t0) * 1e3
        else:
            obs = np.zeros(len(idx))
        cost = tree.cost[idx]
        reward = self.lam * obs - cost
        best = 0
        for j in range(1, len(idx)):
            if reward[j] > reward[best] + TIE_RTOL * (1.0 + abs(reward[best])):
                best = j
        path = nodes[ptr[best]:ptr[best + 1]].copy()
        return Plan(path, float(cost[best]), float(obs[best]), float(reward[best]),
                    {"candidates": int(len(idx)), "tree_size": len(tree), "record": int(idx[best]),
                     "pops": tree.pops})


def _parse_value(text):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def make_agent(spec: str, scenario=None) -> Agent:
    """An agent from its command-line name.

    ``"sp"`` (``"sp:ties=random"``: random tie-breaks); ``"lambda=L"`` (a
    :class:`RewardAgent`, options after colons: ``"lambda=3:preset=code:n=8"``,
    ``"lambda=3:ties=random"``); ``"rpp"`` (RPP given the scenario's prior,
    options after colons: ``"rpp:score=product"``); ``"hop"`` and ``"oro"``
    (hindsight optimisation and optimistic rollout, given the prior:
    ``"hop:k=32"``, ``"oro:k=16:tries=400"``); ``"optimal"`` (the
    Bayes-optimal policy, ``"optimal:max_states=N"``).  The agent's ``name``
    is ``spec`` exactly.

    >>> make_agent("lambda=3:n=2").name, make_agent("lambda=3:n=2").n
    ('lambda=3:n=2', 2)
    """
    if not isinstance(spec, str) or not spec.strip():
        raise InvalidParameterError(f"agent spec must be a non-empty string, got {spec!r}")
    spec = spec.strip()
    head, *rest = spec.split(":")
    opts = {}
    for item in rest:
        if "=" not in item:
            raise InvalidParameterError(f"agent {spec!r}: option {item!r} must look like key=value")
        k, v = item.split("=", 1)
        opts[k.strip().replace("-", "_")] = _parse_value(v.strip())
    key = head.strip().lower()
    if key in ("sp", "shortest", "shortest-path"):
        if set(opts) - {"ties"}:
            raise InvalidParameterError(f"agent {spec!r}: sp takes one option, ties=index|random")
        agent = ShortestPathAgent(**opts)
    elif key.startswith(("lambda=", "lam=")):
        lam = key.split("=", 1)[1]
        try:
            lam_v = float(lam)
        except ValueError:
            raise InvalidParameterError(f"agent {spec!r}: lambda must be a number, got {lam!r}") from None
        try:
            agent = RewardAgent(lam_v, **opts)
        except TypeError as err:
            raise InvalidParameterError(f"agent {spec!r}: {err}") from None
    elif key == "rpp":
        from .rpp import RPPAgent, refuse_waypoints  # lazy: RPP is optional and heavy

        if scenario is None:
            raise InvalidParameterError("agent 'rpp' needs the scenario (its prior is the obstacle probabilities)")
        refuse_waypoints(scenario)
        try:
            agent = RPPAgent(scenario.probabilities, **opts)
        except TypeError as err:
            raise InvalidParameterError(f"agent {spec!r}: {err}") from None
    elif key in ("hop", "oro"):
        from .hindsight import HOPAgent  # lazy: the sampling baselines
        from .rollout import OROAgent

        if scenario is None:
            raise InvalidParameterError(f"agent {key!r} needs the scenario (its prior is the obstacle probabilities)")
        try:
            agent = (HOPAgent if key == "hop" else OROAgent)(scenario.probabilities, **opts)
        except TypeError as err:
            raise InvalidParameterError(f"agent {spec!r}: {err}") from None
    elif key == "optimal":
        from .optimal import OptimalAgent  # lazy: the policy table is heavy

        if scenario is None:
            raise InvalidParameterError("agent 'optimal' needs the scenario (its prior is the obstacle probabilities)")
        try:
            agent = OptimalAgent(scenario, **opts)
        except TypeError as err:
            raise InvalidParameterError(f"agent {spec!r}: {err}") from None
    else:
        raise InvalidParameterError(f"unknown agent {spec!r}; use sp, lambda=L (e.g. lambda=3), rpp, hop, oro or optimal")
    agent.name = spec
    return agent


def parse_agents(text: str) -> list:
    """Split a comma-separated agent list (``"sp,lambda=1,lambda=3"``), refusing repeats."""
    specs = [s.strip() for s in str(text).split(",") if s.strip()]
    if not specs:
        raise InvalidParameterError("no agents given (e.g. --agents sp,lambda=3)")
    dup = {s for s in specs if specs.count(s) > 1}
    if dup:
        raise InvalidParameterError(f"agent {sorted(dup)[0]!r} is listed twice")
    return specs
