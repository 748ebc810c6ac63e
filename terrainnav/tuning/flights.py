"""The missions the tuner flies: connected realisations of the estimate, and every
candidate λ on them with common random numbers under a wall-clock budget.

Realisation ``t`` of the draw stream comes from ``seeds.realization_rng(seed,
t)`` (what ``simulate --seed`` draws), or from ``seeds.stream(seed, *key, t)``
for an independent stream; every candidate on realisation ``t`` gets
``seeds.agent_rng(seed, t, STREAM)`` -- the same tree-sampling stream for
every λ.
"""

from __future__ import annotations

import dataclasses
import math
import time

from ..errors import InvalidScenarioError
from ..scenario import Obstacle, Scenario
from ..seeds import agent_rng, realization_rng, stream
from .result import STREAM


def check_scenario(scenario) -> Scenario:
    """Refuse anything but a :class:`~terrainnav.scenario.Scenario`."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a terrainnav Scenario, got {type(scenario).__name__}")
    return scenario


def check_p_estimate(p_estimate):
    """``p_estimate`` as a float in [0, 1], or None."""
    if p_estimate is None:
        return None
    try:
        p = float(p_estimate)
    except (TypeError, ValueError):
        raise ValueError(f"p estimate must be a probability in [0, 1], got {p_estimate!r}") from None
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p estimate must be a probability in [0, 1], got {p_estimate!r}")
    return p


def scaled_probabilities(scenario, factor) -> Scenario:
    """``scenario`` with every obstacle's probability multiplied by ``factor`` (capped at 1)."""
    obs = tuple(Obstacle(o.edges, min(1.0, o.p * float(factor)), dict(o.meta)) for o in scenario.obstacles)
    return dataclasses.replace(scenario, obstacles=obs, meta=dict(scenario.meta))


def connected_realizations(scenario, trials, seed, *, key=None, max_draws=None):
    """The first ``trials`` realisations of the draw stream that connect every stop to the next
    (start and goal, without waypoints).

    Returns ``(draw_indices, realisations, draws)``.  ``key=None`` draws
    realisation ``t`` with ``realization_rng(seed, t)``; a ``key`` tuple with
    ``stream(seed, *key, t)``, an independent stream.
    """
    from ..tour import tour_cost

    limit = 50 * trials + 200 if max_draws is None else int(max_draws)
    idx, reals, cache = [], [], {}
    g = scenario.graph
    t = 0
    while len(reals) < trials and t < limit:
        rng = realization_rng(seed, t) if key is None else stream(seed, *key, t)
        real = scenario.draw_realization(rng)
        ok = cache.get(real)
        if ok is None:
            ok = tour_cost(g, scenario.stops, open_mask=~scenario.blocked_mask(real))[1]
            cache[real] = ok
        if ok:
            idx.append(t)
            reals.append(real)
        t += 1
    if not reals:
        raise InvalidScenarioError(f"every one of {t} realisations drawn from the estimate cuts the goal "
                                   f"{'or a waypoint ' if scenario.waypoints else ''}off the start; lower the "
                                   "blockage estimate")
    return idx, reals, t


class CandidateFlights:
    """Flies candidate λ on the realisations, caching costs per (λ, realisation); watches the budget.

    λ = 0 flies as the SP agent.  ``costs[lam]`` lists the costs in trial
    order (``inf`` for a mission that hit its step limit).
    """

    def __init__(self, scenario, draw_idx, reals, seed, agent_options, deadline, max_steps):
        self.s, self.idx, self.reals, self.seed = scenario, draw_idx, reals, seed
        self.opts, self.deadline, self.max_steps = agent_options, deadline, max_steps
        self.costs = {}
        self.agents = {}
        self.reward_missions = 0
        self.sp_missions = 0
        self.hit = False

    def agent(self, lam):
        a = self.agents.get(lam)
        if a is None:
            from ..planning.agents import RewardAgent, ShortestPathAgent

            a = ShortestPathAgent() if lam == 0 else RewardAgent(lam, **self.opts)
            self.agents[lam] = a
        return a

    def out_of_time(self):
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.hit = True
        return self.hit

    def extend(self, lams, n) -> bool:
        """Fly every λ in ``lams`` on realisations up to ``n`` (trial-major); False if the budget ran out."""
        from ..mission import run_mission

        for lam in lams:
            self.costs.setdefault(lam, [])
        for t in range(n):
            for lam in lams:
                c = self.costs[lam]
                if len(c) > t:
                    continue
                if t >= 2 and self.out_of_time():      # two realisations each, whatever the budget
                    return False
                m = run_mission(self.s, self.reals[t], self.agent(lam), agent_rng(self.seed, self.idx[t], STREAM),
                                max_steps=self.max_steps)
                c.append(m.cost if m.reached else math.inf)
                if lam == 0:
                    self.sp_missions += 1
                else:
                    self.reward_missions += 1
        return True
