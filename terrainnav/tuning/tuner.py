"""The λ tuner: successive halving over a grid of λ, an SP guard, and a robustness check.

Strategy of the tuner (``N = trials``, ``K`` candidates λ > 0, ``eta = 2``):

1. draw realisations from the estimate until ``N`` of them connect start and
   goal (through every waypoint of the scenario, which each mission flies;
   those that do not are counted and left out, like the paper's "Num. Runs");
2. λ = 0 *is* the SP agent (planner invariant: same mission, trial by trial),
   so it is flown once per realisation as the SP agent and is always a
   candidate (it is also the SP baseline);
3. round ``j`` flies every surviving λ on the first ``n_j`` realisations
   (``n_0 = max(min_trials, N / eta**ceil(log_eta K))``, then ``n_{j+1} =
   eta * n_j`` up to ``N``).  After a round, a λ whose paired 95 % interval of
   ``objective(λ) - objective(best)`` lies above zero is dropped ("clearly
   worse"), and only the best ``ceil(|alive| / eta)`` are kept;
4. the choice is the best objective among the λ that reached the last round
   and λ = 0 (ties go to the smaller λ).  With ``sp_guard`` (default) a λ > 0 is
   chosen only when it is *clearly* better than SP (its paired 95 % interval
   lies below zero); otherwise λ = 0 is kept -- never trust a noisy win.

Missions, realisations and their seeds: :mod:`terrainnav.tuning.flights`.
The result is deterministic for a seed unless ``budget`` cuts the search
short (the result says so in ``budget_hit``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._validation import check_positive_int
from ..errors import InvalidScenarioError
from ..seeds import stream
from .flights import (CandidateFlights, check_p_estimate, check_scenario, connected_realizations,
                      scaled_probabilities)
from .result import TuningResult
from .statistics import OBJECTIVES, cost_stats, objective_value, paired_interval

#: Default λ grid (λ = 0 is always added: it is the SP agent).
DEFAULT_LAMBDAS = (0.0, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0)
#: Robustness: the true p as these multiples of the estimate.
ROBUST_FACTORS = (0.5, 2.0)


def _check(lambdas, objective, trials, min_trials, eta, budget, p_estimate, scenario):
    check_scenario(scenario)
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    from ..planning.utility import check_lambda

    lams = sorted({0.0, *(check_lambda(v) for v in lambdas)})
    trials = check_positive_int(trials, "trials", minimum=2)
    min_trials = min(check_positive_int(min_trials, "min_trials", minimum=2), trials)
    eta = check_positive_int(eta, "eta", minimum=2)
    if budget is not None:
        try:
            budget = float(budget)
        except (TypeError, ValueError):
            raise ValueError(f"budget must be a number of seconds, got {budget!r}") from None
        if not (math.isfinite(budget) and budget > 0):
            raise ValueError(f"budget must be a positive number of seconds, got {budget!r}")
    return lams, trials, min_trials, eta, budget, check_p_estimate(p_estimate)


def _best(lams, costs, n, objective):
    vals = {lam: objective_value(costs[lam][:n], objective) for lam in lams}
    return min(lams, key=lambda lam: (vals[lam], lam)), vals


def tune_lambda(scenario, *, lambdas=DEFAULT_LAMBDAS, objective="mean", p_estimate=None, trials=64,
                min_trials=8, eta=2, seed=0, budget=None, sp_guard=True, robustness=True,
                robust_factors=ROBUST_FACTORS, robust_trials=None, agent_options=None,
                max_steps=None, halving=True) -> TuningResult:
    """Choose the reward weight λ for ``scenario`` by simulation.

    Parameters
    ----------
    scenario : Scenario
        Map, start, goal and obstacles; the obstacles' probabilities are the
        blockage estimate unless ``p_estimate`` is given.
    lambdas : sequence of float
        Candidates (λ = 0, the SP agent, is always added).
    objective : {"mean", "mean+std", "cvar90"}
        Minimised over the realisations' costs (``cvar90``: mean of the worst 10 %).
    p_estimate : float, optional
        Every obstacle's probability (``Scenario.with_probability``).
    trials : int
        Realisations (connected ones) a finalist is flown on.
    min_trials : int
        Realisations of the first round.
    eta : int
        Halving rate: each round keeps ``ceil(alive / eta)`` and flies ``eta`` times more.
    seed : int
        Seed of every draw (:mod:`terrainnav.tuning.flights`).
    budget : float, optional
        Wall-clock seconds for the whole run (search, then robustness); when it
        runs out, the search stops and decides on what it has.
    sp_guard : bool
        Keep λ = 0 unless the best λ > 0 is clearly better than SP (module docstring).
    robustness : bool
        Also fly the chosen λ and SP with every probability times ``robust_factors``.
    robust_trials : int, optional
        Realisations per robustness factor (default ``trials``).
    agent_options : dict, optional
        Keywords of :class:`~terrainnav.planning.agents.RewardAgent` (``n, r, m, preset``...).
    max_steps : int, optional
        Per-mission step limit (``run_mission``); a mission that hits it costs ``inf``.
    halving : bool
        False flies every λ on all ``trials`` realisations (the full grid).

    Returns
    -------
    TuningResult

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.scenario import Obstacle, Scenario
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 2.0, 2.0])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.0),))
    >>> r = tune_lambda(s, lambdas=[1, 3], trials=4, min_trials=2, robustness=False)
    >>> r.chosen_lambda, r.sp["mean"]
    (0.0, 2.0)
    """
    lams, trials, min_trials, eta, budget, p_estimate = _check(lambdas, objective, trials, min_trials, eta,
                                                              budget, p_estimate, scenario)
    seed = int(seed)
    t0 = time.perf_counter()
    deadline = None if budget is None else t0 + budget
    est = scenario if p_estimate is None else scenario.with_probability(p_estimate)
    idx, reals, draws = connected_realizations(est, trials, seed)
    n_max = len(reals)
    run = CandidateFlights(est, idx, reals, seed, dict(agent_options or {}), deadline, max_steps)
    boot = stream(seed, 4)
    pos = [lam for lam in lams if lam > 0]
    alive = list(pos)
    dropped = {}
    rounds = []
    n_rounds = math.ceil(math.log(len(pos), eta) - 1e-9) if len(pos) > 1 and halving else 0
    n = n_max if not halving else min(n_max, max(min_trials, math.ceil(n_max / eta ** n_rounds)))
    while True:
        ok = run.extend([0.0] + alive, n)
        rounds.append({"trials": n, "alive": list(alive)})
        if not ok or n >= n_max or not alive:
            break
        best, vals = _best([0.0] + alive, run.costs, n, objective)
        for lam in list(alive):
            if lam == best:
                continue
            lo, _ = paired_interval(run.costs[lam][:n], run.costs[best][:n], objective, boot)
            if lo > 0:
                alive.remove(lam)
                dropped[lam] = (n, "clearly worse")
        keep = math.ceil(len(rounds[-1]["alive"]) / eta)
        if len(alive) > keep:
            order = sorted(alive, key=lambda lam: (vals[lam], lam))
            for lam in order[keep:]:
                alive.remove(lam)
                dropped[lam] = (n, "halving")
        n = min(n_max, eta * n)
    if not run.hit:
        run.extend([0.0], n_max)
    finalists = [0.0] + alive
    common = min(len(run.costs[lam]) for lam in finalists)
    best, vals = _best(finalists, run.costs, common, objective)
    chosen = best
    guard_note = None
    if best > 0:
        lo, hi = paired_interval(run.costs[best][:common], run.costs[0.0][:common], objective, boot)
        if sp_guard and not hi < 0:
            chosen = 0.0
            guard_note = (lo, hi)
    cands = []
    for lam in lams:
        c = run.costs.get(lam, [])
        st = cost_stats(c)
        d = dropped.get(lam)
        cands.append({"lambda": lam, **st, "objective_value": objective_value(c, objective),
                      "dropped_after": None if d is None else d[0], "reason": None if d is None else d[1]})
    sp = cost_stats(run.costs[0.0])
    cc = run.costs[chosen][:common]
    spc = run.costs[0.0][:common]
    g = np.asarray(spc) - np.asarray(cc)
    glo, ghi = (0.0, 0.0) if chosen == 0 else paired_interval(spc, cc, "mean")
    gain = {"mean": float(g.mean()), "ci95": [glo, ghi], "trials": common}
    bc = run.costs[best][:common]
    blo, bhi = (0.0, 0.0) if best == 0 else paired_interval(spc, bc, "mean")
    best_gain = {"lambda": best, "mean": float(np.mean(np.asarray(spc) - np.asarray(bc))), "ci95": [blo, bhi],
                 "trials": common}
    reason = _reason(chosen, best, vals, objective, common, run.costs, guard_note, dropped, boot)
    res = TuningResult(chosen, objective, best, cands, sp, gain, best_gain, reason, p_estimate, trials, draws, n_max,
                       rounds, run.reward_missions, len(pos) * n_max, run.sp_missions, budget, run.hit,
                       0.0, seed, bool(sp_guard), [], reals, {k: list(v) for k, v in run.costs.items()})
    if robustness:
        # when SP is kept, show the best lambda > 0 as well (a finalist, else the best dropped one)
        pool = alive or [lam for lam in pos if run.costs.get(lam)]
        runner_up = min(pool, key=lambda lam: (objective_value(run.costs[lam], objective), lam)) if pool else None
        res.robustness = _robustness(est, chosen, runner_up, robust_factors, robust_trials or trials, seed,
                                     dict(agent_options or {}), deadline, max_steps, run)
    res.budget_hit = run.hit
    res.elapsed_s = time.perf_counter() - t0
    return res


def _reason(chosen, best, vals, objective, n, costs, guard_note, dropped, boot):
    what = {"mean": "mean cost", "mean+std": "mean + std of cost", "cvar90": "mean of the worst 10 % of costs"}[
        objective]
    early = sorted(lam for lam, (k, _) in dropped.items() if k < n)
    tail = ""
    if early:
        tail = "; " + ", ".join(f"{lam:g}" for lam in early) + " dropped early as worse"
    if guard_note is not None:
        lo, hi = guard_note
        return (f"lambda = 0 (the SP agent) kept: the best lambda > 0 (lambda = {best:g}, {what} {vals[best]:.3f} "
                f"vs SP {vals[0.0]:.3f}) is not clearly better (difference {lo:+.3f} .. {hi:+.3f}, 95 %) "
                f"over {n} realisations{tail}")
    if chosen == 0:
        return f"no lambda > 0 beats SP's {what} ({vals[0.0]:.3f}) over {n} realisations{tail}"
    lo, hi = paired_interval(costs[0.0][:n], costs[chosen][:n], objective, boot)
    return (f"lambda = {chosen:g} has the lowest {what} ({vals[chosen]:.3f}) over {n} realisations, "
            f"{vals[0.0] - vals[chosen]:.3f} below SP (95 %: {lo:.3f} .. {hi:.3f}){tail}")


def _robustness(est, chosen, runner_up, factors, trials, seed, opts, deadline, max_steps, main):
    """Chosen λ (and the best λ > 0 when SP was kept) against SP at p times each factor."""
    lams = [0.0, chosen] if chosen != 0 else ([0.0, runner_up] if runner_up else [0.0])
    out = []
    main.extend(lams, len(main.reals))         # the runner-up may have been dropped early
    rows = [(1.0, est, main)]
    for k, f in enumerate(factors):
        s = scaled_probabilities(est, f)
        try:
            idx, reals, _ = connected_realizations(s, trials, seed, key=(5, k))
        except InvalidScenarioError:
            continue
        run = CandidateFlights(s, idx, reals, seed, opts, deadline, max_steps)
        run.hit = False
        run.extend(lams, len(reals))
        main.hit = main.hit or run.hit
        rows.append((f, s, run))
    rows.sort(key=lambda r: r[0])
    for f, s, run in rows:
        m = min(len(run.costs.get(lam, [])) for lam in lams)
        if m < 2:
            continue
        ps = s.probabilities
        p = float(ps[0]) if len(ps) and np.all(ps == ps[0]) else None
        agents = {("sp" if lam == 0 else f"lambda={lam:g}"): cost_stats(run.costs[lam][:m]) for lam in lams}
        look = lams[-1]
        spc, lc = run.costs[0.0][:m], run.costs[look][:m]
        g = float(np.mean(np.asarray(spc) - np.asarray(lc)))
        ci = [0.0, 0.0] if look == 0 else list(paired_interval(spc, lc, "mean"))
        out.append({"factor": f, "p": p, "trials": m, "agents": agents,
                    "gain": {"lambda": look, "mean": g, "ci95": ci}})
    return out
