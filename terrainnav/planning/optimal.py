"""The Bayes-optimal agent: exact dynamic programming over (node, knowledge state).

:class:`OptimalAgent` is given the prior (the scenario's obstacle
probabilities, independent) and conditions it on the mission being feasible
(the start reaches the goal), the worlds the experiments average over.  It
observes exactly what ``run_mission`` delivers to every agent (``vis(v)`` at
each node it stands on) and follows the policy of least expected cost,
computed by :class:`~terrainnav.planning.optimal_table.PolicyTable` (see its
module for the method and what is stored).  Its expected cost is therefore a
lower bound on every agent's expected cost over those worlds.

- ``expected_cost`` (and ``Plan.info["expected"]`` at each plan, the
  expected cost-to-go from there) comes from the table;
- each plan is the policy's route to the next node that reveals something new
  (or to the goal); the agent replans whenever its knowledge state changes;
- the table is built once per scenario (when the agent is made with a
  scenario, else at the first ``begin``) and kept across missions on it; the
  first plan after a build reports ``build_ms``;
- a state outside the table (a leg to another target, or a realisation the
  conditioned prior excludes) gets a table rooted where the agent stands; when
  no world of the prior lets it reach its target from there, the agent acts
  like SP on what it knows (``Plan.info["kind"] = "fallback-sp"``).
"""

from __future__ import annotations

import numbers

import numpy as np

from .._validation import check_memory
from ..errors import InvalidParameterError
from .base import Agent, Knowledge, Plan
from .optimal_table import DEFAULT_MAX_STATES, PolicyTable
from .sampling import shortest_path

#: Largest ``max_states`` accepted.
MAX_STATES_LIMIT = 10 ** 9
#: Bytes a knowledge state takes at the least (key 16, entry pointer 8, one value 16).
STATE_BYTES = 40


def check_max_states(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)) \
            or not 1 <= value <= MAX_STATES_LIMIT:
        raise InvalidParameterError(f"max_states must be an integer in 1..{MAX_STATES_LIMIT:,}, got {value!r}")
    # the least a state costs: its key, its entry pointer and one stored value
    check_memory(int(value) * STATE_BYTES, f"an optimal policy table of max_states={int(value):,}")
    return int(value)


class OptimalAgent(Agent):
    """The Bayes-optimal policy for the scenario's prior, conditioned on a feasible mission.

    Parameters
    ----------
    scenario : Scenario, optional
        Build the policy now (so an over-limit scenario is refused here);
        otherwise at the first :meth:`begin`.
    max_states : int
        Refuse (:class:`~terrainnav.errors.InvalidParameterError`) a policy of
        more knowledge states.
    prune : bool
        Skip the states no optimal route can reach (same values, fewer
        states; see :class:`~terrainnav.planning.optimal_table.PolicyTable`).

    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> from terrainnav.scenario import Scenario, Obstacle
    >>> g = Graph.from_edges(4, [[0, 1], [1, 3], [0, 2], [2, 3]], [1.0, 1.0, 2.5, 2.5])
    >>> s = Scenario(g, Visibility.incident_only(g), 0, 3, (Obstacle([2], 0.5),))  # edge 2 is 1-3
    >>> OptimalAgent(s).expected_cost      # look at 1: 0-1-3 (2) or 0-1-0-2-3 (7); 0-2-3 costs 5
    4.5
    """

    name = "optimal"

    def __init__(self, scenario=None, *, max_states: int = DEFAULT_MAX_STATES, prune: bool = True):
        self.max_states = check_max_states(max_states)
        if not isinstance(prune, (bool, np.bool_)):
            raise InvalidParameterError(f"prune must be true or false, got {prune!r}")
        self.prune = bool(prune)
        self._table = None
        self._fresh = False
        self._extra = None
        self._planned = None
        self._fallback = False
        self._interest = None
        if scenario is not None:
            self._build(scenario)

    def __repr__(self):
        t = self._table
        return "OptimalAgent(not built)" if t is None else \
            f"OptimalAgent({t.n_uncertain} uncertain obstacles, {t.n_states:,} states)"

    def _build(self, scenario):
        self._table = PolicyTable(scenario, max_states=self.max_states, prune=self.prune)
        self._fresh = True

    @property
    def table(self) -> PolicyTable | None:
        """The policy from the scenario's start to its goal (None before it is built)."""
        return self._table

    @property
    def expected_cost(self) -> float:
        """Expected cost of the optimal policy over the feasible worlds (``nan`` before it is built)."""
        return float("nan") if self._table is None else self._table.expected_cost

    # -- mission state -------------------------------------------------------
    def begin(self, scenario, rng=None) -> None:
        if self._table is None or self._table.scenario is not scenario:
            self._build(scenario)
        self._extra = None
        self._planned = None
        self._fallback = False
        self._interest = scenario.obstacle_mask()

    def interest(self):
        """Only the obstacle edges (what the mission watches anyway)."""
        return self._interest

    def needs_replan(self, knowledge: Knowledge, newly_blocked, remaining) -> bool:
        """Replan whenever the knowledge state differs from the one the plan was made for."""
        if self._fallback or self._planned is None:
            return super().needs_replan(knowledge, newly_blocked, remaining)
        return self._table.state_of(knowledge) != self._planned

    # -- deciding --------------------------------------------------------------
    def _decide(self, table, knowledge):
        v = int(knowledge.node)
        a, b = table.state_of(knowledge)
        if table.sees_new(a, v):
            # not observed here yet (the mission's first plan): plan for the likeliest view
            a, b = table.likeliest(a, b, v)
        res = table.decide(a, b, v)
        return None if res is None else (res[0], res[1], (a, b))

    def plan(self, knowledge: Knowledge) -> Plan | None:
        """The optimal route to the next node that reveals something new, or to the target."""
        s = knowledge.scenario
        if self._table is None or self._table.scenario is not s:
            self.begin(s)
        target = knowledge.target
        info = {}
        if self._fresh:
            info["build_ms"] = self._table.build_ms
            self._fresh = False
        res, table = None, None
        if not self._fallback:
            for table in (self._table, self._extra):
                if table is not None and table.target == target:
                    res = self._decide(table, knowledge)
                    if res is not None:
                        break
            if res is None:
                table = PolicyTable(s, target=target, root=int(knowledge.node),
                                    known=self._table.state_of(knowledge), max_states=self.max_states,
                                    prune=self.prune)
                self._extra = table
                info["rooted_ms"] = table.build_ms
                res = self._decide(table, knowledge) if table.n_worlds else None
        if res is None:
            self._fallback, self._planned = True, None
            path, cost = shortest_path(s.graph, knowledge.node, target, open_mask=knowledge.open_mask)
            return None if path is None else Plan(path, cost, info={**info, "kind": "fallback-sp"})
        path, value, state = res
        if path is None:
            return None
        self._planned = state
        info.update(kind="goal" if int(path[-1]) == target else "look", expected=value, states=table.n_states)
        return Plan(path, s.graph.path_cost(path), info=info)
