"""Trial records: one agent on one realisation, its trials-CSV row, and the summary over many.

A :class:`Trial` is what :func:`terrainnav.simulate.simulate`, the paper's
experiments and ``rpp-scaling`` produce: the mission's outcome plus the
realisation flown (``blocked``) and, in ``extra``, any further columns a
caller adds (an experiment's ``p``, ``map``, ``preset``...).

The trials CSV has :data:`COLUMNS` first -- the first seven are the core
``trial, agent, cost, steps, replans, plan_ms, reached`` -- then the ``extra``
keys in first-seen order, then the walked route's figures
(:data:`FIGURE_COLUMNS`, :mod:`terrainnav.route_stats`) when the records have
them, then, when some record flew waypoints, :data:`WAYPOINT_COLUMNS`.  Costs are written with ``repr`` (every bit kept),
flags as ``0``/``1``, ``plan_ms`` (wall time) to the microsecond, a realisation
as ``;``-joined obstacle indices.

:func:`summarize` leaves runs whose realisation cuts the goal off the start
(``connected=False``) out of the means and counts them, like the paper's
"Num. Runs".
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_open
from .errors import InvalidScenarioError

#: Trials CSV columns, always first (the core seven, then the rest of a record).
COLUMNS = ("trial", "agent", "cost", "steps", "replans", "plan_ms", "reached",
           "connected", "true_cost", "status", "vantage_points", "blocked")
#: The core columns every trials CSV starts with.
CORE_COLUMNS = COLUMNS[:7]
#: The walked route's figures, last in the CSV: metres, degrees, Tobler seconds, the cost's unit
#: (``terrainnav.route_stats.TRIAL_FIGURES``, which measures them).
FIGURE_COLUMNS = ("length_m", "length_3d_m", "ascent_m", "descent_m", "max_slope_deg", "time_s", "cost_unit")
#: A tour's columns, at the very end when some record flew waypoints: the waypoints in the order
#: flown (``;``-joined node ids), how many were reached, and the step at which each was.
WAYPOINT_COLUMNS = ("waypoints", "waypoints_reached", "waypoint_steps")


@dataclass
class Trial:
    """One agent on one realisation (a row of the trials CSV)."""

    trial: int
    agent: str
    cost: float
    steps: int
    replans: int
    plan_ms: float
    reached: bool
    connected: bool
    true_cost: float
    status: str
    vantage_points: int
    blocked: tuple
    extra: dict = field(default_factory=dict)
    mission: object = field(default=None, repr=False, compare=False)
    figures: dict = field(default_factory=dict)
    waypoints: tuple = ()
    waypoint_steps: tuple = ()

    @classmethod
    def of_mission(cls, trial: int, agent: str, mission, *, extra=None, keep: bool = False,
                   figures=None) -> "Trial":
        """The record of ``mission`` (a :class:`~terrainnav.mission.Mission`), flown as trial ``trial``.

        ``figures``: the walked route's :data:`FIGURE_COLUMNS`
        (:func:`terrainnav.route_stats.trial_figures`), when measured.
        """
        m = mission
        return cls(int(trial), agent, m.cost, m.steps, m.replans, m.plan_ms, m.reached, m.connected, m.true_cost,
                   m.status, len(m.vantage_points), tuple(m.blocked), dict(extra or {}), m if keep else None,
                   dict(figures or {}), tuple(getattr(m, "waypoints", ())), tuple(getattr(m, "waypoint_steps", ())))

    @property
    def waypoints_reached(self) -> int:
        """How many of the waypoints the mission reached."""
        return len(self.waypoint_steps)

    def column(self, name: str):
        """The value of column ``name`` (a :data:`COLUMNS` field or an ``extra`` key)."""
        return getattr(self, name) if name in COLUMNS else self.extra[name]

    def row(self) -> dict:
        """The trials-CSV row (strings and ints) of every column of this record."""
        out = {"trial": self.trial, "agent": self.agent, "cost": repr(float(self.cost)), "steps": self.steps,
               "replans": self.replans, "plan_ms": f"{self.plan_ms:.3f}", "reached": int(self.reached),
               "connected": int(self.connected), "true_cost": repr(float(self.true_cost)),
               "status": self.status, "vantage_points": self.vantage_points,
               "blocked": ";".join(str(i) for i in self.blocked)}
        out.update({k: csv_value(v) for k, v in self.extra.items() if k not in out})
        out.update({k: csv_value(v) for k, v in self.figures.items() if k not in out})
        if self.waypoints:
            out.update(waypoints=csv_value(self.waypoints), waypoints_reached=self.waypoints_reached,
                       waypoint_steps=csv_value(self.waypoint_steps))
        return out

    def replace(self, **changes) -> "Trial":
        """A copy with ``changes`` (fields; ``extra`` merged into the current extras)."""
        extra = {**self.extra, **changes.pop("extra", {})}
        return dataclasses.replace(self, extra=extra, **changes)


def csv_value(v):
    """A value as a CSV field: flags as 0/1, floats with ``repr``, sequences ``;``-joined.

    >>> csv_value(True), csv_value(0.1), csv_value((1, 4)), csv_value("x")
    (1, '0.1', '1;4', 'x')
    """
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return ";".join(str(x) for x in v)
    return v


def csv_columns(records) -> list:
    """:data:`COLUMNS`, then every ``extra`` key of ``records`` in first-seen order."""
    cols = list(COLUMNS)
    seen = set(cols)
    for r in records:
        for k in r.extra:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    for r in records:  # the route figures come after every extra column
        for k in r.figures:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    if any(r.waypoints for r in records):  # and a tour's columns last
        cols += [c for c in WAYPOINT_COLUMNS if c not in seen]
    return cols


def write_trials_csv(records, path, *, line_end: str = "\r\n") -> Path:
    """Write the trials CSV of ``records`` atomically; returns the path.

    ``line_end`` ends every line: ``"\\r\\n"`` (RFC 4180, what ``simulate``
    writes) or ``"\\n"`` (the experiments' output folders).  A record without
    one of the extra columns leaves it empty.
    """
    records = list(records)
    cols = csv_columns(records)
    path = Path(path)
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, restval="", lineterminator=line_end)
        w.writeheader()
        for r in records:
            w.writerow(r.row())
    return path


def read_trials_csv(path) -> list:
    """Read a trials CSV back into :class:`Trial` records (extra columns as strings)."""
    p = Path(path)
    try:
        fh = open(p, newline="")
    except OSError as err:
        raise InvalidScenarioError(f"{p}: cannot read trials CSV: {err.strerror or err}") from err
    with fh:
        rd = csv.DictReader(fh)
        names = rd.fieldnames or []
        missing = [c for c in CORE_COLUMNS if c not in names]
        if missing:
            raise InvalidScenarioError(f"{p}: not a trials CSV (missing column {missing[0]!r})")
        extra = [c for c in names if c not in COLUMNS and c not in FIGURE_COLUMNS and c not in WAYPOINT_COLUMNS]
        figs = [c for c in FIGURE_COLUMNS if c in names]
        out = []
        for row in rd:
            out.append(Trial(int(row["trial"]), row["agent"], float(row["cost"]), int(row["steps"]),
                             int(row["replans"]), float(row["plan_ms"]), row["reached"] in ("1", "True"),
                             row.get("connected", "1") in ("1", "True"),
                             float(row.get("true_cost") or "nan"), row.get("status", ""),
                             int(row.get("vantage_points") or 0), _ints(row.get("blocked")),
                             {k: row[k] for k in extra}, None, {k: row[k] for k in figs if row[k] != ""},
                             _ints(row.get("waypoints")), _ints(row.get("waypoint_steps"))))
    return out


def _ints(field) -> tuple:
    """A ``;``-joined CSV field of integers as a tuple (empty or absent: ``()``)."""
    return tuple(int(i) for i in (field or "").split(";") if i)


def mean_std(values) -> tuple:
    """Mean and (population) standard deviation; NaN for no values.

    >>> mean_std([1.0, 3.0]), mean_std([])
    ((2.0, 1.0), (nan, nan))
    """
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std())


def summarize(records, by=("agent",)) -> list:
    """One row per group of ``by`` (columns, in first-seen order): means over counted runs.

    A run is counted when its realisation connects start and goal and the
    agent reached the goal.  Keys: the ``by`` columns, ``runs`` (connected
    trials), ``disconnected``, ``unreached`` (connected but not reached; 0
    unless a step limit hit), ``mean, std`` (population std) of realised cost,
    ``mean_plan_ms`` and ``mean_replans`` over the counted runs.
    """
    groups: dict = {}
    for r in records:
        groups.setdefault(tuple(r.column(k) for k in by), []).append(r)
    rows = []
    for key, rs in groups.items():
        ok = [r for r in rs if r.connected and r.reached]
        mean, std = mean_std([r.cost for r in ok])
        rows.append({
            **dict(zip(by, key)),
            "runs": sum(r.connected for r in rs),
            "disconnected": sum(not r.connected for r in rs),
            "unreached": sum(r.connected and not r.reached for r in rs),
            "mean": mean,
            "std": std,
            "mean_plan_ms": mean_std([r.plan_ms for r in ok])[0],
            "mean_replans": mean_std([r.replans for r in ok])[0],
        })
    return rows


def format_summary(rows) -> str:
    """The per-agent summary table as text."""
    head = f"{'agent':<16} {'runs':>6} {'cut off':>8} {'mean cost':>11} {'std':>9} {'plan ms':>10} {'replans':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['agent']:<16} {r['runs']:>6d} {r['disconnected']:>8d} {r['mean']:>11.3f} "
                     f"{r['std']:>9.3f} {r['mean_plan_ms']:>10.2f} {r['mean_replans']:>8.2f}")
    if any(r["unreached"] for r in rows):
        lines.append("warning: some connected runs did not reach the goal (step limit)")
    return "\n".join(lines)
