"""The planner's objective D: the weighted sum of the effectors' errors (paper 2.3.1), on
batches of frames, in compiled passes (:mod:`kinematics.planning.kernels`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinematics.errors import fail
from kinematics.model import ArticulatedModel
from kinematics.planning.contracts import Gaze, Reach
from kinematics.planning.kernels import TERM_GAZE, term_errors, weighted_sum


class Objective:
    """D = sum of weighted effector errors, evaluated on batches of frames.

    Parameters
    ----------
    model : ArticulatedModel
    terms : sequence of Reach / Gaze
    """

    def __init__(self, model: ArticulatedModel, terms: Sequence) -> None:
        terms = tuple(terms)
        if not terms:
            raise fail("terms", terms, "give at least one Reach or Gaze term")
        self.terms = terms
        self._weights = np.array([t.weight for t in terms], dtype=float)
        m = len(terms)
        self._kind = np.zeros(m, dtype=np.int64)
        self._frame = np.zeros(m, dtype=np.int64)
        self._offset, self._direction, self._target = np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3))
        for i, t in enumerate(terms):
            if not isinstance(t, (Reach, Gaze)):
                raise fail("terms", t, "expected Reach or Gaze terms")
            e = model.effector(t.effector)
            if isinstance(t, Gaze):
                if e.direction is None:
                    raise fail("gaze effector", t.effector, "needs an effector with a direction (e.g. 'eyes')")
                self._kind[i], self._direction[i] = TERM_GAZE, e.direction
            self._frame[i], self._offset[i], self._target[i] = e.frame, e.offset, t.target

    def errors(self, T: np.ndarray) -> np.ndarray:
        """Unweighted error of each term; T (K, n+1, 4, 4) -> (K, n_terms) [m or rad]."""
        return term_errors(T, self._kind, self._frame, self._offset, self._direction, self._target)

    def distances(self, T: np.ndarray) -> np.ndarray:
        """D of each frame set; T (K, n+1, 4, 4) -> (K,)."""
        return weighted_sum(self.errors(T), self._weights)
