"""The baselines table's statistics: expected cost, optimality gap and gains over SP, with paired intervals.

Every agent flies the same realisations, so an agent is compared with the
optimum (or with SP) on the realisations both counted (connected and
reached), as paired differences: the gap is ``mean(agent - optimal) /
mean(optimal)`` and its interval the Student-t interval of the mean paired
difference over the same denominator (the denominator's own noise is left
out, which the pairing makes small).
"""

from __future__ import annotations

import math

import numpy as np

from ..tuning.statistics import mean_ci, paired_interval
from .output import fmt

#: The agents gains are stated against.
SP_RULES = {"sp": "index", "sp:ties=random": "random"}
LABELS = {"optimal": "Optimal", "sp": "SP (ties=index)", "sp:ties=random": "SP (ties=random)",
          "lambda=1": "λ = 1", "lambda=3": "λ = 3", "lambda=tuned": "λ tuned", "rpp": "RPP",
          "hop": "HOP (K = 32)", "oro": "ORO (K = 32)"}


def counted(records, group, agent) -> dict:
    """``{(map, trial): (cost, plan_ms)}`` of the counted runs of ``agent`` in ``group``."""
    return {(r.extra["map"], r.trial): (r.cost, r.plan_ms) for r in records
            if r.agent == agent and r.extra["group"] == group and r.connected and r.reached}


def relative(a: dict, b: dict, sign=1.0):
    """``sign * (mean(a) - mean(b)) / mean(b)`` in percent over the shared keys, with its paired interval."""
    keys = sorted(set(a) & set(b))
    if not keys:
        return math.nan, math.nan, math.nan
    x = np.array([a[k][0] for k in keys])
    y = np.array([b[k][0] for k in keys])
    base = float(y.mean())
    if base == 0:
        return math.nan, math.nan, math.nan
    d = float((x - y).mean())
    lo, hi = paired_interval(x, y) if len(keys) > 1 else (-math.inf, math.inf)
    lo, hi = sorted((sign * lo, sign * hi))
    return 100 * sign * d / base + 0.0, 100 * lo / base + 0.0, 100 * hi / base + 0.0   # + 0.0: no "-0.0"


def agent_rows(records, info, agents, has_optimal, skipped=None) -> list:
    """One row per (map group, agent), in map then agent order; ``skipped`` maps (group, agent) to a note."""
    skipped = skipped or {}
    groups = list(dict.fromkeys(d["group"] for d in info))
    rows = []
    for grp in groups:
        maps = [d for d in info if d["group"] == grp]
        opt = counted(records, grp, "optimal")
        sps = {rule: counted(records, grp, a) for a, rule in SP_RULES.items()}
        for agent in agents:
            mine = counted(records, grp, agent)
            row = {"map": grp, "agent": agent, "label": LABELS.get(agent, agent),
                   "obstacles": "/".join(str(d["obstacles"]) for d in maps)}
            if agent == "optimal" and not mine:
                if grp in ("plateau-6", "procedural-small"):
                    row["note"] = "not run" if has_optimal else "not run: no optimal agent in this installation"
                    rows.append(row)
                continue
            n_trials = sum(1 for r in records if r.agent == agent and r.extra["group"] == grp)
            if not n_trials:
                if (grp, agent) in skipped:
                    rows.append({**row, "note": skipped[(grp, agent)]})
                continue
            costs = np.array([v[0] for v in mine.values()])
            lo, hi = mean_ci(costs)
            row.update(n_runs=len(mine), n_trials=n_trials, mean=float(costs.mean()) if len(costs) else math.nan,
                       ci_lo=lo, ci_hi=hi, plan_ms=float(np.mean([v[1] for v in mine.values()])) if mine else math.nan)
            if opt:
                row["gap_pct"], row["gap_lo"], row["gap_hi"] = relative(mine, opt)
            for rule, sp in sps.items():
                g, glo, ghi = relative(mine, sp, sign=-1.0)
                row[f"gain_{rule}_pct"], row[f"gain_{rule}_lo"], row[f"gain_{rule}_hi"] = g, glo, ghi
            if agent == "lambda=tuned":
                row["lambda"] = "/".join(f"{d['tuned_lambda']:g}" for d in maps)
            rows.append(row)
    return rows


def _interval(row, key, digits):
    lo, hi = row.get(f"{key}_lo"), row.get(f"{key}_hi")
    if lo is None or hi is None or math.isnan(lo) or math.isnan(hi):
        return ""
    return f" [{fmt(lo, digits)}, {fmt(hi, digits)}]"


def with_text(rows) -> list:
    """``rows`` plus the Markdown cells that print a value with its interval (``cost_text``, ``gap_text``, ...)."""
    out = []
    for r in rows:
        r = dict(r)
        if "mean" in r:
            r["cost_text"] = fmt(r["mean"]) + _interval({"x_lo": r["ci_lo"], "x_hi": r["ci_hi"]}, "x", 2)
        for key in ("gap", "gain_index", "gain_random"):
            if f"{key}_pct" in r and not math.isnan(r[f"{key}_pct"]):
                r[f"{key}_text"] = fmt(r[f"{key}_pct"], 1) + _interval(r, key, 1)
        out.append(r)
    return out


def row_columns() -> list:
    """Markdown columns of the table (``write_table``), over :func:`with_text` rows."""
    return [("map", "Map", str), ("label", "Agent", str), ("cost_text", "E[cost] [95 % CI]", str),
            ("gap_text", "Gap vs optimal % [CI]", str), ("gain_index_text", "Gain vs SP(index) % [CI]", str),
            ("gain_random_text", "Gain vs SP(random) % [CI]", str),
            ("plan_ms", "Planning ms/mission", lambda x: fmt(x, 1)), ("n_runs", "Runs", str),
            ("lambda", "λ", str), ("note", "Note", str)]
