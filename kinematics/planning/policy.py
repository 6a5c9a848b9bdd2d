"""The co-operation policy (paper Fig. 4c): which agent acts at a local minimum.

Every agent follows one protocol (:class:`~kinematics.planning.contracts.Intervention`):
``name``, ``attempts`` (how often it may act in one episode, the run of local minima between
two escapes) and ``propose(state) -> Proposal | None`` (None: it cannot help here). The planner
records each proposal it carries out as an :class:`~kinematics.planning.InterventionEvent`,
with whether the trajectory then got below the best distance it had at the minimum.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from kinematics.errors import check_int, fail
from kinematics.planning.connect import ConnectEscape
from kinematics.planning.contracts import Intervention, PlannerState, Proposal
from kinematics.planning.guidance import MotionCaptureGuidance
from kinematics.planning.operators import Operator
from kinematics.planning.posture import Backtrack, PosturePerturbation
from kinematics.planning.sampling import SamplingEscape
from kinematics.planning.step import StepEscalation


class CooperationPolicy:
    """Which agent acts at a local minimum (paper Fig. 4c): ordered escalation.

    At each local minimum the agents are asked in order; the first that has attempts left in
    this episode (the run of minima since the trajectory last got below its best distance) and
    proposes something acts. When all decline, the plan ends at a local minimum.

    Parameters
    ----------
    agents : sequence of agents, names unique, in the order to escalate through
    rounds : when every agent has declined, start the escalation again, up to this many times
        in one episode (the random agents may find another way the second time)
    """

    def __init__(self, agents: Sequence[Intervention], rounds: int = 1) -> None:
        self.rounds = check_int("rounds", rounds, low=1)
        self._round, self._since = 1, 0
        agents = tuple(agents)
        if not agents:
            raise fail("agents", agents, "give at least one intervention agent")
        names = [getattr(a, "name", None) for a in agents]
        for a, name in zip(agents, names, strict=True):
            if not isinstance(name, str) or not callable(getattr(a, "propose", None)):
                raise fail("agents", a, "expected agents with a name and propose(state)")
        if len(set(names)) != len(names):
            raise fail("agents", names, "agent names must be unique within a policy")
        self.agents = agents

    def begin(self) -> None:
        self._round, self._since = 1, 0
        for a in self.agents:
            if hasattr(a, "begin"):
                a.begin()

    def choose(self, state: PlannerState, episode: Sequence[str]) -> tuple[str, Proposal] | None:
        if not episode:
            self._round, self._since = 1, 0         # a new episode starts a new escalation
        while True:
            used = list(episode[self._since:])
            for agent in self.agents:
                if used.count(agent.name) >= getattr(agent, "attempts", 1):
                    continue
                proposal = agent.propose(state)
                if proposal is not None:
                    return agent.name, proposal
            if self._round >= self.rounds or not used:
                return None
            self._round, self._since = self._round + 1, len(episode)


def default_policy(demonstration: Any = None, operator: Operator | None = None) -> CooperationPolicy:
    """The automatic escalation: a longer step, a new posture, backtracking, the demonstration
    (when given), a short RRT (the paper's agents, in their order), then the complete agent,
    RRT-Connect to the goal postures; an operator, when given, is asked first."""
    agents = [] if operator is None else [operator]
    agents += [StepEscalation(), PosturePerturbation(), Backtrack()]
    if demonstration is not None:
        agents.append(MotionCaptureGuidance(demonstration))
    agents.append(SamplingEscape())
    agents.append(ConnectEscape())
    return CooperationPolicy(agents, rounds=2)
