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


def _check_agent(agent: Any) -> None:
    if not isinstance(getattr(agent, "name", None), str) or not callable(getattr(agent, "propose", None)):
        raise fail("agents", agent, "expected agents with a name and propose(state)")


class CooperationPolicy:
    """Which agent acts at a local minimum (paper Fig. 4c): ordered escalation, then a final agent.

    At each local minimum the agents are asked in order; the first that has attempts left in
    this episode (the run of minima since the trajectory last got below its best distance by
    the escape distance) and proposes something acts. When all decline, the ``final`` agent
    (the complete one, RRT-Connect in :func:`default_policy`) is asked; when it declines too,
    the plan ends at a local minimum.

    Cheap agents can "help" forever without getting anywhere: each escapes its minimum by a
    little, the next minimum starts a new episode and the escalation starts again, so a plan
    could spend every intervention before the final agent is asked. The policy therefore also
    tracks progress over the whole plan. Progress is *meaningful* when the plan's best distance
    halves its gap to eps (falls to eps + (mark - eps) / 2, mark the best distance when progress
    was last counted): the gap is scale-free, and a plan that keeps halving it reaches in about
    log2(D0 / eps) such steps, so the rule never stops a plan that is getting there. When the
    cheaper agents have acted ``patience`` times since the last meaningful progress, the final
    agent is asked first at the next minimum, ahead of the escalation (it keeps its own
    ``attempts`` per episode; the count starts again once it has acted). And the last
    intervention a plan may use (``PlannerState.interventions_left``) is reserved for the final
    agent, so the ``max_interventions`` budget never starves it. The paper's agents keep their
    place ahead of it otherwise, and every event still names the agent that acted.

    Parameters
    ----------
    agents : sequence of agents, names unique, in the order to escalate through
    rounds : when every agent has declined, start the escalation again, up to this many times
        in one episode (the random agents may find another way the second time)
    final : the agent asked when the others fail (see above); None: the plain escalation
    patience : cheaper-agent interventions without meaningful progress before the final agent
        is asked first; None: ``rounds`` times the number of cheaper agents, i.e. each gets on
        average as many tries per halving of the gap as one episode would give it
    """

    def __init__(self, agents: Sequence[Intervention], rounds: int = 1, final: Intervention | None = None,
                 patience: int | None = None) -> None:
        self.rounds = check_int("rounds", rounds, low=1)
        self._round, self._since = 1, 0
        cheap = tuple(agents)
        if not cheap and final is None:
            raise fail("agents", agents, "give at least one intervention agent")
        for a in cheap + (() if final is None else (final,)):
            _check_agent(a)
        self.final = final
        self.agents = cheap + (() if final is None else (final,))
        names = [a.name for a in self.agents]
        if len(set(names)) != len(names):
            raise fail("agents", names, "agent names must be unique within a policy")
        self._cheap = cheap
        self.patience = (max(1, self.rounds * len(cheap)) if patience is None
                         else check_int("patience", patience, low=1))
        self._mark: float | None = None
        self._stall = 0

    def begin(self) -> None:
        self._round, self._since = 1, 0
        self._mark, self._stall = None, 0
        for a in self.agents:
            if hasattr(a, "begin"):
                a.begin()

    def _progress(self, state: PlannerState) -> None:
        """Count meaningful progress: the plan's best distance halved its gap to eps."""
        if self._mark is None or state.best_distance <= state.eps + (self._mark - state.eps) / 2:
            self._mark, self._stall = state.best_distance, 0

    def _ask_final(self, state: PlannerState) -> tuple[str, Proposal] | None:
        proposal = self.final.propose(state)
        if proposal is None:
            return None
        self._stall = 0
        return self.final.name, proposal

    def choose(self, state: PlannerState, episode: Sequence[str]) -> tuple[str, Proposal] | None:
        if not episode:
            self._round, self._since = 1, 0         # a new episode starts a new escalation
        self._progress(state)
        final = self.final
        left = state.interventions_left
        if final is not None and left is not None and left <= 1:
            return self._ask_final(state)            # the last intervention is the final agent's
        asked_final = False
        if final is not None and self._stall >= self.patience and self._has_attempts(final, episode):
            asked_final = True
            picked = self._ask_final(state)
            if picked is not None:
                return picked
        while True:
            for agent in self._cheap:
                if not self._has_attempts(agent, episode):
                    continue
                proposal = agent.propose(state)
                if proposal is not None:
                    self._stall += 1
                    return agent.name, proposal
            if final is not None and not asked_final and self._has_attempts(final, episode):
                asked_final = True
                picked = self._ask_final(state)
                if picked is not None:
                    return picked
            if self._round >= self.rounds or not episode[self._since:]:
                return None
            self._round, self._since = self._round + 1, len(episode)
            asked_final = False

    def _has_attempts(self, agent: Intervention, episode: Sequence[str]) -> bool:
        return list(episode[self._since:]).count(agent.name) < getattr(agent, "attempts", 1)


def default_policy(demonstration: Any = None, operator: Operator | None = None) -> CooperationPolicy:
    """The automatic escalation: a longer step, a new posture, backtracking, the demonstration
    (when given), a short RRT (the paper's agents, in their order), then the complete agent,
    RRT-Connect to the goal postures, as the policy's ``final`` agent (asked when the others
    decline, when they stop making progress, and always at the last intervention); an
    operator, when given, is asked first of the cheaper agents (and counts among them)."""
    agents = [] if operator is None else [operator]
    agents += [StepEscalation(), PosturePerturbation(), Backtrack()]
    if demonstration is not None:
        agents.append(MotionCaptureGuidance(demonstration))
    agents.append(SamplingEscape())
    return CooperationPolicy(agents, rounds=2, final=ConnectEscape())
