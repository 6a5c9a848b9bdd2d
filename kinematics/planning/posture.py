"""Posture agents: a new configuration at a local minimum, or a step back along the trajectory."""

from __future__ import annotations

import numpy as np

from kinematics.errors import check_finite_number, check_int
from kinematics.planning.contracts import PlannerState, Proposal
from kinematics.planning.motion import free_prefix, interpolate


class PosturePerturbation:
    """Change the configuration q: a seeded random walk of the active joints, collision-free.

    Parameters
    ----------
    magnitude : float [rad], how far the walk goes (infinity norm)
    tries : int, random directions tried before giving up
    attempts : int, how often it may act per episode
    """

    name = "posture_perturbation"

    def __init__(self, magnitude: float = 0.3, tries: int = 20, attempts: int = 3) -> None:
        self.magnitude = check_finite_number("magnitude", magnitude, low=0.0, low_open=True)
        self.tries = check_int("tries", tries, low=1)
        self.attempts = check_int("attempts", attempts, low=1)

    def propose(self, state: PlannerState) -> Proposal | None:
        """The first try whose walk is free and ends off the trajectory, or None.

        With the planner's compiled screening the tries run in one compiled call
        (:meth:`PlannerState.first_free_walk`): the directions of all tries are drawn at once,
        then the Generator is put back and only the rows used are drawn again, so it moves on
        as one draw per try would (``normal`` of size (t, m) gives the values of t draws of
        size m). The proposal, the checks counted and the stream are those of :meth:`propose_plain`.
        """
        rng, m = state.rng, len(state.active)
        saved = rng.bit_generator.state
        U = rng.normal(size=(self.tries, m))
        got = state.first_free_walk(U, self.magnitude)
        if got is None:
            rng.bit_generator.state = saved
            return self.propose_plain(state)
        found, W = got
        used = self.tries if found < 0 else found + 1
        if used < self.tries:                    # give back the draws not used
            rng.bit_generator.state = saved
            rng.normal(size=(used, m))
        return None if W is None else self._proposal(W)

    def propose_plain(self, state: PlannerState) -> Proposal | None:
        """:meth:`propose` one try at a time in Python (any planner state)."""
        for _ in range(self.tries):
            W = self._walk(state, state.rng.normal(size=len(state.active)))
            if len(free_prefix(state, W)) == len(W) and not state.visited(W[-1]):
                return self._proposal(W)
        return None

    def _walk(self, state: PlannerState, u: np.ndarray) -> np.ndarray:
        """The walk of one try, u (m,) the drawn direction of the active joints (not written)."""
        act = np.asarray(state.active)
        lo, hi = state.model.tree.qlim[act, 0], state.model.tree.qlim[act, 1]
        u = u / max(np.abs(u).max(), 1e-12)
        goal = state.q.copy()
        goal[act] = np.clip(state.q[act] + self.magnitude * u, lo, hi)
        return interpolate(state.q, goal, state.dq)

    def _proposal(self, walk: np.ndarray) -> Proposal:
        return Proposal(postures=walk, detail=f"walk of {self.magnitude:g} rad in {len(walk)} steps")


class Backtrack:
    """Go back ``k`` steps along the trajectory and forbid the abandoned postures (tabu)."""

    name = "backtrack"

    def __init__(self, k: int = 5, attempts: int = 2) -> None:
        self.k = check_int("k", k, low=1)
        self.attempts = check_int("attempts", attempts, low=1)

    def propose(self, state: PlannerState) -> Proposal | None:
        k = min(self.k, len(state.path) - 1)
        if k < 1:
            return None
        back = state.path[-k - 1:-1][::-1]
        return Proposal(postures=back, tabu=state.path[-k:], detail=f"back {k} steps, {k} postures tabu")
