"""The one small interface every agent implements, and what it sees.

``run_mission`` (``terrainnav.mission``) owns the loop of Algorithm 1 and the
bookkeeping; an agent only decides routes:

1. ``begin(scenario, rng)`` once per mission (reset; an agent may cache work
   that depends only on the scenario across missions), and
   ``begin_leg(knowledge)`` at each waypoint reached, before the next leg's
   first plan;
2. ``plan(knowledge)`` -> :class:`Plan` from ``knowledge.node`` to
   ``knowledge.target`` (the current leg's stop) on the *known* graph,
   called before the first observation, at the start of each later leg, and
   whenever ``needs_replan`` says so or the current plan has been walked to
   its end without reaching the target (RPP's walk to a vantage point);
   returning ``None`` means "the target is unreachable on what I know";
3. ``needs_replan(knowledge, newly_blocked, remaining)`` after each
   observation; the default (SP and Algorithm 1) is "a newly seen blocked
   edge lies on the rest of my intended path".

Agents never see the true blockages: ``Knowledge`` holds only what has been
observed.  Agents never mutate ``Knowledge``; ``run_mission`` does.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Knowledge:
    """What the agent knows at one moment of a mission.

    Attributes
    ----------
    scenario : Scenario
        The map, start and goal (obstacle probabilities are *not* for planners,
        except RPP, which is given the prior explicitly).
    node : int
        Where the agent stands.
    open_mask : ndarray of bool, shape (n_edges,)
        Undirected edges not known to be blocked (the known graph).
    observed : ndarray of bool, shape (n_edges,)
        Undirected edges observed so far (their true status is known), among
        the edges the mission watches: those that may be blocked and the
        agent's :meth:`Agent.interest`.
    step : int
        Steps walked so far.
    walked : list of int
        Nodes walked so far, start first, ``node`` last.
    goal : int, optional
        Where the agent is heading now, the current leg's target; ``None``
        (the default) means the scenario's goal.  Agents plan to :attr:`target`.
    leg : int
        The current leg: the agent is heading from ``scenario.stops[leg]`` to
        ``scenario.stops[leg + 1]`` (0 without waypoints).
    """

    scenario: object
    node: int
    open_mask: np.ndarray
    observed: np.ndarray
    step: int = 0
    walked: list = field(default_factory=list)
    goal: int | None = None
    leg: int = 0

    @property
    def target(self) -> int:
        """The node the agent is heading for: :attr:`goal`, else the scenario's goal."""
        return int(self.scenario.goal if self.goal is None else self.goal)


@dataclass
class Plan:
    """An intended route from the agent's node to the goal (or to a vantage point).

    ``path`` is an int64 node array starting at the agent's node.  ``cost`` is
    its cost on the known graph; ``obs_reward`` and ``reward`` are filled in by
    reward-based agents (``reward = lam * obs_reward - cost``); ``info`` holds
    agent-specific extras (e.g. the number of candidates scored).
    """

    path: np.ndarray
    cost: float
    obs_reward: float = 0.0
    reward: float = float("nan")
    info: dict = field(default_factory=dict)


class Agent(ABC):
    """Base class of ``ShortestPathAgent``, ``RewardAgent`` and ``RPPAgent``."""

    #: The name used on the command line and in trials CSV (``sp``, ``lambda=3``, ``rpp``).
    name: str = "agent"

    def begin(self, scenario, rng: np.random.Generator) -> None:
        """Reset for a new mission on ``scenario``."""

    def begin_leg(self, knowledge: Knowledge) -> None:
        """A leg after the first starts: ``knowledge.node`` is the waypoint just reached
        and ``knowledge.target`` the next stop (``run_mission`` calls :meth:`plan` next).

        The default does nothing; :meth:`interest` is read again afterwards.
        """

    def interest(self):
        """Edges whose observation this agent reads, besides those that may be blocked.

        ``run_mission`` observes, at each node, only the edges that may be
        blocked plus these (bool mask over undirected edges, valid after
        :meth:`begin`), so an on-demand visibility never computes a whole row.
        ``None`` (the default, the safe answer) means every edge.
        """
        return None

    @abstractmethod
    def plan(self, knowledge: Knowledge) -> Plan | None:
        """A route from ``knowledge.node``; None when the goal is unreachable."""

    def needs_replan(self, knowledge: Knowledge, newly_blocked: np.ndarray, remaining: np.ndarray) -> bool:
        """True when a newly observed blocked edge lies on the rest of the intended path.

        ``newly_blocked`` holds undirected edge ids just observed blocked;
        ``remaining`` is the rest of the intended path, current node first.
        """
        if len(newly_blocked) == 0 or len(remaining) < 2:
            return False
        on_path = knowledge.scenario.graph.path_edges(remaining)
        return bool(np.isin(on_path, newly_blocked).any())
