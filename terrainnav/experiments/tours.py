"""The waypoints experiment's table: each agent's tour and separate-legs costs and λ's gain over SP on both.

A *run* is one tour on one realisation; the separate legs of that tour on
that realisation are summed into one ``legs`` cost.  Runs whose realisation
disconnects some leg are left out (the tour could not be completed by
anyone), as the paper's "Num. Runs" leaves out disconnected trials.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from .output import fmt
from .sweep import agent_key, agent_label

MODES = ("tour", "legs")
#: Bootstrap resamples of the tours for the confidence interval of ``tour - legs``, and their seed.
BOOTSTRAP = 1000
BOOTSTRAP_SEED = 0


def _flights(records) -> dict:
    """``(map, tour, order, agent, trial) -> {mode: (cost, connected)}``, the legs summed."""
    out = defaultdict(dict)
    for r in records:
        e = r.extra
        k = (e["map"], int(e["tour"]), e["order"], r.agent, int(r.trial))
        cost, conn = out[k].get(e["mode"], (0.0, True))
        out[k][e["mode"]] = (cost + float(r.cost), conn and bool(r.connected))
    return out


def gain(sp, lam) -> float:
    """Relative gain of an agent over SP: ``1 - mean(lam) / mean(sp)`` (NaN without runs).

    >>> round(gain([10.0, 12.0], [9.0, 11.0]), 4)
    0.0909
    """
    if not len(sp) or not np.mean(sp):
        return math.nan
    return float(1.0 - np.mean(lam) / np.mean(sp))


def summarize_tours(records, agents, tours):
    """Table rows per (map, waypoint count, order), one ``all`` row per (map, order), and the overall answer.

    Each row: ``map``, ``n_waypoints`` (or ``"all"``), ``order``, ``n_tours``,
    ``n_runs``, ``expected_cost`` (mean over its tours), per agent and mode
    ``<agent>_<mode>`` (mean cost), per λ agent ``gain_<agent>_<mode>``
    (:func:`gain`) and ``tour_minus_legs_<agent>`` (the gain on tours less the
    gain on the separate legs) with ``_lo`` / ``_hi``, its 95 % interval
    (:func:`gain_difference`, the tours resampled) and ``_text``, and per
    agent ``memory_<agent>`` (the share of the separate legs' cost the tour
    saves, ``1 - tour / legs``).  ``overall``: per order and λ
    agent, the mean over maps of the ``all`` rows' gains on tours and on legs.
    """
    flights = _flights(records)
    expected = {(t["map"], t["tour"], t["order"]): t["expected_cost"] for t in tours}
    n_wp = {(t["map"], t["tour"]): t["n_waypoints"] for t in tours}
    maps = list(dict.fromkeys(t["map"] for t in tours))
    orders = list(dict.fromkeys(t["order"] for t in tours))
    rows = []
    for name in maps:
        counts = sorted({n for (m, _), n in n_wp.items() if m == name})
        for order in orders:
            for count in [*counts, "all"]:
                ts = sorted(t for (m, t), n in n_wp.items() if m == name and (count == "all" or n == count))
                rows.append(_row(flights, agents, name, order, count, ts, expected))
    overall = {}
    for order in orders:
        alls = [r for r in rows if r["order"] == order and r["n_waypoints"] == "all"]
        for a in agents[1:]:
            k = agent_key(a)
            for mode in MODES:
                vals = [r[f"gain_{k}_{mode}"] for r in alls if math.isfinite(r[f"gain_{k}_{mode}"])]
                overall[f"{order}_gain_{k}_{mode}"] = float(np.mean(vals)) if vals else math.nan
    return rows, overall


def gain_difference(sp, lam, clusters, *, resamples=BOOTSTRAP, seed=BOOTSTRAP_SEED):
    """``(d, lo, hi)``: ``d`` = gain on tours - gain on separate legs (:func:`gain` of columns 0 and 1
    of ``sp`` and ``lam``, arrays of shape (runs, 2)), and its 95 % percentile interval over
    ``resamples`` bootstrap draws of the ``clusters`` (the tours: a tour is drawn with all its runs).

    >>> sp = np.array([[10.0, 10.0], [10.0, 10.0]]); lam = np.array([[8.0, 9.0], [8.0, 9.0]])
    >>> [round(x, 6) for x in gain_difference(sp, lam, [0, 1], resamples=50)]
    [0.1, 0.1, 0.1]
    """
    sp, lam, clusters = np.asarray(sp, float), np.asarray(lam, float), np.asarray(clusters)
    if not len(sp):
        return math.nan, math.nan, math.nan

    def diff(idx):
        g = 1.0 - lam[idx].mean(axis=0) / sp[idx].mean(axis=0)
        return float(g[0] - g[1])

    ids = np.unique(clusters)
    members = [np.flatnonzero(clusters == c) for c in ids]
    rng = np.random.default_rng(seed)
    draws = [diff(np.concatenate([members[i] for i in rng.integers(0, len(ids), len(ids))]))
             for _ in range(int(resamples))]
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return diff(np.arange(len(sp))), float(lo), float(hi)


def _row(flights, agents, name, order, count, ts, expected) -> dict:
    costs = {(a, mode): [] for a in agents for mode in MODES}
    which = []  # the tour of each run
    runs = 0
    trials = sorted({k[4] for k in flights if k[0] == name and k[2] == order and k[1] in ts})
    for t in ts:
        for trial in trials:
            got = [flights.get((name, t, order, a, trial)) for a in agents]
            if any(f is None or set(f) != set(MODES) for f in got):
                continue
            if not all(f[mode][1] for f in got for mode in MODES):
                continue  # some leg is cut off on this realisation
            runs += 1
            which.append(t)
            for a, f in zip(agents, got):
                for mode in MODES:
                    costs[(a, mode)].append(f[mode][0])
    row = {"map": name, "n_waypoints": count, "order": order, "n_tours": len(ts), "n_runs": runs,
           "expected_cost": float(np.mean([expected[(name, t, order)] for t in ts])) if ts else math.nan}
    for a in agents:
        for mode in MODES:
            c = costs[(a, mode)]
            row[f"{agent_key(a)}_{mode}"] = float(np.mean(c)) if c else math.nan
        tour, legs = costs[(a, "tour")], costs[(a, "legs")]
        row[f"memory_{agent_key(a)}"] = 1.0 - float(np.mean(tour)) / float(np.mean(legs)) if tour else math.nan
    sp = agents[0]
    both = {a: np.column_stack([costs[(a, "tour")], costs[(a, "legs")]]) if runs else np.empty((0, 2))
            for a in agents}
    for a in agents[1:]:
        k = agent_key(a)
        for mode in MODES:
            row[f"gain_{k}_{mode}"] = gain(costs[(sp, mode)], costs[(a, mode)])
        d, lo, hi = gain_difference(both[sp], both[a], which)
        row[f"tour_minus_legs_{k}"], row[f"tour_minus_legs_{k}_lo"], row[f"tour_minus_legs_{k}_hi"] = d, lo, hi
        row[f"tour_minus_legs_{k}_text"] = points(row, f"tour_minus_legs_{k}")
    return row


def pct(x) -> str:
    """A share as a signed percentage (``+3.2 %``); blank for NaN."""
    return "" if x is None or not math.isfinite(float(x)) else f"{100 * float(x):+.1f} %"


def points(row, key) -> str:
    """``tour - legs`` in percentage points with its interval: ``+5.8 [+1.4, +10.5]``."""
    d, lo, hi = row.get(key), row.get(f"{key}_lo"), row.get(f"{key}_hi")
    if d is None or not math.isfinite(float(d)):
        return ""
    return f"{100 * d:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}]"


def table_columns(agents) -> list:
    """Columns of ``table.md``: map, waypoints, order, runs, tour costs, gains on tours and on legs,
    their difference with its interval, and what the memory saves."""
    cols = [("map", "Map", str), ("n_waypoints", "Waypoints", str), ("order", "Order", str),
            ("n_runs", "Runs", str), ("expected_cost", "Expected (prior)", fmt)]
    cols += [(f"{agent_key(a)}_tour", f"{agent_label(a)} tour", fmt) for a in agents]
    for a in agents[1:]:
        cols += [(f"gain_{agent_key(a)}_tour", f"gain {agent_label(a)}: tour", pct),
                 (f"gain_{agent_key(a)}_legs", f"gain {agent_label(a)}: legs", pct)]
    cols += [(f"tour_minus_legs_{agent_key(a)}_text", f"tour − legs {agent_label(a)} (points, 95 % CI)", str)
             for a in agents[1:]]
    cols += [(f"memory_{agent_key(a)}", f"memory {agent_label(a)}", pct) for a in agents]
    return cols
