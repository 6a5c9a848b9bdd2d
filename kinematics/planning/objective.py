"""The planner's objective D: the weighted sum of the effectors' errors (paper 2.3.1), on
batches of frames, in compiled passes (:mod:`kinematics.planning.kernels`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinematics.errors import fail
from kinematics.model import ArticulatedModel
from kinematics.planning.contracts import Gaze, Reach
from kinematics.planning.kernels import TERM_GAZE, ObjectiveArrays, term_errors, weighted_sum


class Objective:
    """D = sum of weighted effector errors, evaluated on batches of frames.

    Parameters
    ----------
    model : ArticulatedModel
    terms : sequence of Reach / Gaze

    Attributes
    ----------
    terms : the terms, as given
    arrays : ObjectiveArrays, the terms as the compiled kernels read them (built once)
    """

    def __init__(self, model: ArticulatedModel, terms: Sequence) -> None:
        terms = tuple(terms)
        if not terms:
            raise fail("terms", terms, "give at least one Reach or Gaze term")
        self.terms = terms
        weights = np.array([t.weight for t in terms], dtype=float)
        m = len(terms)
        kind, frame = np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.int64)
        offset, direction, target = np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3))
        for i, t in enumerate(terms):
            if not isinstance(t, (Reach, Gaze)):
                raise fail("terms", t, "expected Reach or Gaze terms")
            e = model.effector(t.effector)
            if isinstance(t, Gaze):
                if e.direction is None:
                    raise fail("gaze effector", t.effector, "needs an effector with a direction (e.g. 'eyes')")
                kind[i], direction[i] = TERM_GAZE, e.direction
            frame[i], offset[i], target[i] = e.frame, e.offset, t.target
        # need[j]: joint j moves a frame a term reads (the candidates' D rebuild only those)
        need = np.ascontiguousarray(model.tree.ancestors[frame].any(axis=0))
        self.arrays = ObjectiveArrays(kind, frame, offset, direction, target, weights, need)

    def errors(self, T: np.ndarray) -> np.ndarray:
        """Unweighted error of each term; T (K, n+1, 4, 4) -> (K, n_terms) [m or rad]."""
        a = self.arrays
        return term_errors(T, a.kind, a.frame, a.offset, a.direction, a.target)

    def distances(self, T: np.ndarray) -> np.ndarray:
        """D of each frame set; T (K, n+1, 4, 4) -> (K,)."""
        return weighted_sum(self.errors(T), self.arrays.weights)
