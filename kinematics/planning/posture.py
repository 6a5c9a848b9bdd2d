"""Posture agents: a new configuration at a local minimum, or a step back along the trajectory."""

from __future__ import annotations

import numpy as np

from kinematics.errors import check_finite_number, check_int
from kinematics.planning.contracts import PlannerState, Proposal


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

        The tries run in one compiled call (:meth:`PlannerState.first_free_walk`, the walk
        written once: :func:`kinematics.planning.walk_kernels.walk`): the directions of all tries
        are drawn at once, then the Generator is put back and only the rows used are drawn again,
        so it moves on as one draw per try would (``normal`` of size (t, m) gives the values of t
        draws of size m).
        """
        rng, m = state.rng, len(state.active)
        saved = rng.bit_generator.state
        U = rng.normal(size=(self.tries, m))
        found, W = state.first_free_walk(U, self.magnitude)
        used = self.tries if found < 0 else found + 1
        if used < self.tries:                    # give back the draws not used
            rng.bit_generator.state = saved
            rng.normal(size=(used, m))
        return None if W is None else self._proposal(W)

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
