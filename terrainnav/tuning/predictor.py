"""Does a map reward looking?  A map-only predictor of what looking saves over SP.

No simulation: a handful of Dijkstra searches (see :func:`predict_gain`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._io import jsonable
from ..errors import GoalUnreachable
from ..seeds import stream
from .flights import check_p_estimate, check_scenario


@dataclass
class GainPrediction:
    """The map-only estimate of what looking can save (see :func:`predict_gain`).

    ``float(prediction)`` is ``gain``.

    Attributes
    ----------
    gain : float
        Predicted expected cost saved by the best single look (>= 0, cost units).
    gain_pct : float
        ``gain`` as a percentage of SP's predicted expected cost.
    sp_cost : float
        Unblocked shortest-path cost.
    exposure : float
        SP's predicted expected loss to blockages it meets (``sum p * loss``).
    vantage : int or None
        Node of the best look (None when no look pays).
    detour : float
        Extra cost of passing through ``vantage``.
    coverage : float
        Share of ``exposure`` visible from ``vantage``.
    risks : int
        Risks on SP's route that it would discover late.
    source : str
        ``"obstacles"`` or ``"utility"`` (no obstacles: SP's edges weighted by U(e)).
    """

    gain: float
    gain_pct: float
    sp_cost: float
    exposure: float
    vantage: object
    detour: float
    coverage: float
    risks: int
    source: str

    def __float__(self):
        return float(self.gain)

    def to_dict(self) -> dict:
        return jsonable({k: getattr(self, k) for k in ("gain", "gain_pct", "sp_cost", "exposure", "vantage",
                                                        "detour", "coverage", "risks", "source")})


def _risks(scenario, p, path, path_edges, seed, agent_options):
    """``(edge groups, probabilities)`` that can block SP's route."""
    on = np.zeros(scenario.graph.n_edges, bool)
    on[path_edges] = True
    probs = scenario.probabilities if p is None else np.full(scenario.n_obstacles, float(p))
    if scenario.n_obstacles:
        groups = [(o.edges, float(q)) for o, q in zip(scenario.obstacles, probs) if q > 0 and on[o.edges].any()]
        return groups, "obstacles"
    from ..planning.sampling import short_diverse_paths
    from ..planning.utility import edge_utility

    opts = {"n": 4, "r": 4, "m": 1, **{k: v for k, v in (agent_options or {}).items() if k in ("n", "r", "m")}}
    rng = stream(seed, 6)
    u = np.zeros(scenario.graph.n_edges)
    for _ in range(4):
        u += edge_utility(short_diverse_paths(scenario.graph, scenario.start, scenario.goal, rng=rng, **opts)) / 4
    q = 0.5 if p is None else float(p)
    groups = [(np.array([e]), q * float(u[e])) for e in np.unique(path_edges) if u[e] > 0]
    return groups, "utility"


def predict_gain(scenario, *, p=None, seed=0, agent_options=None) -> GainPrediction:
    """Predict, from the map alone, how much looking saves over SP.

    A one-look value-of-information model, first order in the risks, built
    from the risky edges SP relies on, the vantage points that see them, and
    the detour to reach those points:

    1. SP's route ``P`` on the unblocked map.  The *risks* are the obstacles
       (probability ``p_o``) that cut ``P``; a map without obstacles stands
       in its route's edges, each at risk ``p * U(e)`` (edge utility: the
       edges every short route shares are the chokepoints).
    2. SP discovers risk ``o`` at ``u_o``, the first node of ``P`` that sees
       it (SP looks passively too).  Its loss if ``o`` is blocked is
       ``loss_o = d_P(s, u_o) + d_{-o}(u_o, g) - d_{-o}(s, g)``: the walk in
       and the detour from there, against knowing from the start.
    3. Looking first from ``v`` costs ``detour(v) = d(s, v) + d(v, g) - d(s, g)``
       if nothing it sees is blocked, and ``extra_o(v) = d(s, v) +
       d_{-o}(v, g) - d_{-o}(s, g)`` if ``o`` is; ``v`` is credited for ``o``
       only if it sees ``o`` and its shortest way from ``s`` does not need
       ``o`` (``d_{-o}(s, v) = d(s, v)``).  Its value is
       ``G(v) = sum_{o seen from v} p_o max(0, loss_o - extra_o(v))
       - detour(v) prod_{o seen from v} (1 - p_o)``.
    4. The prediction is ``max(0, max_v G(v))``.

    A scenario with waypoints is predicted leg by leg (each leg a start-goal
    pair, one look per leg, nothing carried over from one leg to the next)
    and the legs summed: ``gain``, ``sp_cost``, ``exposure`` and ``risks`` are
    sums, ``coverage`` the share of the tour's exposure the legs' looks see,
    ``vantage`` and ``detour`` those of the leg whose look gains most.

    Cost: one Dijkstra per risk plus two; no simulation.  Ignores risks SP
    meets only after a replan and several looks, so it ranks maps rather than
    forecasting the tuned gain exactly (``docs/tuning.md`` measures how well).

    Parameters
    ----------
    scenario : Scenario
    p : float, optional
        Probability of every obstacle (default: the scenario's; 0.5 for a map
        without obstacles).
    seed : int
        Seeds the utility trees (maps without obstacles only).
    agent_options : dict, optional
        ``n, r, m`` of those trees.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.scenario import Obstacle, Scenario
    >>> from terrainnav.visibility import Visibility
    >>> # route 0-1-3 (cost 2) or 0-2-4-3 (cost 3); edge 2 (1-3) may be blocked and
    >>> # node 2, one step off the route, sees it (edges are numbered by sorted ends)
    >>> g = Graph.from_edges(5, [[0, 1], [0, 2], [1, 3], [2, 4], [3, 4]], [1, 1, 1, 1, 1.0])
    >>> vis = Visibility.from_lists(g, [[0, 1], [0, 2], [1, 2, 3], [2, 4], [3, 4]])
    >>> s = Scenario(g, vis, 0, 3, (Obstacle([2], 0.5),))
    >>> pred = predict_gain(s)
    >>> round(pred.gain, 3), pred.vantage, round(pred.exposure, 3)
    (0.5, 2, 1.0)
    """
    from ..planning.sampling import shortest_distances, shortest_path

    check_scenario(scenario)
    p = check_p_estimate(p)
    if scenario.waypoints:
        return _tour_prediction(scenario, p, seed, agent_options)
    g = scenario.graph
    s, t = scenario.start, scenario.goal
    path, sp_cost = shortest_path(g, s, t)
    if path is None:
        raise GoalUnreachable(f"goal {t} cannot be reached from start {s} even with nothing blocked")
    pe = g.path_edges(path)
    prefix = np.concatenate([[0.0], np.cumsum(g.cost[g.path_slots(path)])])
    groups, source = _risks(scenario, p, path, pe, seed, agent_options)
    d_s = shortest_distances(g, s)
    d_t = shortest_distances(g, t, reverse=True)
    detour = d_s + d_t - sp_cost
    vis = scenario.visibility
    rows = {}

    def row(v):
        r = rows.get(v)
        if r is None:
            r = rows[v] = vis.row(v)
        return r

    risks = []          # (blocked mask, p, loss, d_-o(., g), way to v free of o)
    for edges, q in groups:
        blk = np.zeros(g.n_edges, bool)
        blk[edges] = True
        dt_o = shortest_distances(g, t, open_mask=~blk, reverse=True)
        if not np.isfinite(dt_o[s]):
            continue                        # cuts the goal off: left out, like the tuner does
        k = next(i for i, v in enumerate(path) if blk[row(int(v))].any())
        loss = prefix[k] + dt_o[path[k]] - dt_o[s]
        if loss > 1e-12 and q > 0:
            ds_o = shortest_distances(g, s, open_mask=~blk)
            free = ds_o <= d_s * (1 + 1e-12) + 1e-12        # the way to v does not need o
            risks.append((blk, q, float(loss), dt_o, free))
    exposure = float(sum(q * loss for _, q, loss, _, _ in risks))
    best, best_v, cover = 0.0, None, 0.0
    if risks:
        cand = np.flatnonzero(np.isfinite(detour) & (detour < exposure + 1e-12))
        for v in cand:
            r = row(int(v))
            val, miss, seen = 0.0, 1.0, 0.0
            for blk, q, loss, dt_o, free in risks:
                if free[v] and blk[r].any():
                    extra = d_s[v] + dt_o[v] - dt_o[s]
                    val += q * max(0.0, loss - extra)
                    miss *= 1.0 - q
                    seen += q * loss
            val -= detour[v] * miss
            if val > best + 1e-12:
                best, best_v, cover = val, int(v), seen / exposure
    expected = sp_cost + exposure
    return GainPrediction(float(best), float(100.0 * best / expected), float(sp_cost), exposure, best_v,
                          float(detour[best_v]) if best_v is not None else 0.0, float(cover), len(risks), source)


def _tour_prediction(scenario, p, seed, agent_options) -> GainPrediction:
    """:func:`predict_gain` of each leg of a tour, summed (see there)."""
    import dataclasses

    legs = [predict_gain(dataclasses.replace(scenario, start=a, goal=b, waypoints=()), p=p, seed=seed,
                         agent_options=agent_options)
            for a, b in zip(scenario.stops[:-1], scenario.stops[1:])]
    gain = sum(x.gain for x in legs)
    sp_cost = sum(x.sp_cost for x in legs)
    exposure = sum(x.exposure for x in legs)
    best = max(legs, key=lambda x: x.gain)
    seen = sum(x.coverage * x.exposure for x in legs if x.vantage is not None)
    return GainPrediction(float(gain), float(100.0 * gain / (sp_cost + exposure)), float(sp_cost), float(exposure),
                          best.vantage if best.gain > 0 else None, best.detour if best.gain > 0 else 0.0,
                          float(seen / exposure) if exposure > 0 else 0.0, sum(x.risks for x in legs), legs[0].source)
