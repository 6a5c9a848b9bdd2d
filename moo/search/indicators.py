"""Indicators of a study's objectives: their senses, normalisation, hypervolume, non-dominance.

Every fact about an objective (sense, natural range) comes from :mod:`ergo.objectives`; this
module applies them to the objectives of one study. ``F`` is always ``(N, n_obj)`` in the
study's objective order.
"""

from __future__ import annotations

import numpy as np

from ergo import objectives
from kinematics.errors import InputError

from ..study import Study

HV_REFERENCE = 1.1   # the hypervolume's reference point in normalised space, on every axis


def n_cases(study: Study) -> int:
    """The number of (mannequin, task) cases of a study: the range of accessibility."""
    return len(study.members) * len(study.tasks)


def attempts(study: Study) -> int:
    """K, the plans per case (``EvaluationSettings.accessibility_attempts``; 1 for a summary
    of a run made before the setting existed)."""
    return int(getattr(study.evaluation, "accessibility_attempts", 1))


def accessibility_range(study: Study) -> int:
    """The largest accessibility of a study: every case with K distinct solutions."""
    return n_cases(study) * attempts(study)


def natural(study: Study, F: np.ndarray) -> np.ndarray:
    """Objectives as minimised -> their natural sense (maximised ones negated back); (N, n_obj)."""
    return objectives.natural(study.objectives, F)


def minimised(study: Study, F: np.ndarray) -> np.ndarray:
    """Objectives in their natural sense -> all minimised; (N, n_obj), the inverse of :func:`natural`."""
    return objectives.minimised(study.objectives, F)


def normalised(study: Study, F: np.ndarray) -> np.ndarray:
    """Minimised objectives scaled to [0, 1] by their natural ranges (accessibility by the
    number of cases times K, RULA 1-7), for a hypervolume with a fixed reference point; (N, n_obj)."""
    return objectives.normalised(study.objectives, F, accessibility_range(study))


def hypervolume(study: Study, F: np.ndarray) -> float:
    """Hypervolume of minimised objectives F (N, n_obj) in the normalised space, reference
    ``HV_REFERENCE`` per axis; 0 for no point."""
    from pymoo.indicators.hv import HV

    F = np.atleast_2d(np.asarray(F, dtype=float))
    if len(F) == 0:
        return 0.0
    if not np.all(np.isfinite(F)):         # pymoo's HV loops forever on NaN
        raise InputError(f"hypervolume: {int(np.sum(~np.isfinite(F)))} objective values are not finite "
                         "(NaN or infinite): the archive holds values no evaluation gives")
    return float(HV(ref_point=np.full(F.shape[1], HV_REFERENCE))(normalised(study, F)))


def non_dominated(F: np.ndarray, G: np.ndarray | None = None) -> np.ndarray:
    """Indices of the feasible non-dominated rows of F (N, n_obj), minimised, with constraints
    G (N, n_constr) feasible when <= 0; all rows are candidates if none is feasible."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    F = np.atleast_2d(np.asarray(F, dtype=float))
    if not np.all(np.isfinite(F)):
        raise InputError("the front: some objective values are not finite (NaN or infinite)")
    idx = np.arange(len(F))
    if G is not None and np.size(G):
        feasible = np.all(np.atleast_2d(G) <= 0, axis=1)
        if feasible.any():
            idx = idx[feasible]
    if len(idx) == 0:
        return idx
    front = NonDominatedSorting().do(F[idx], only_non_dominated_front=True)
    return np.sort(idx[front])
