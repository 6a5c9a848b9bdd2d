"""Accessibility: how many (mannequin, task) plans reach their target, and by what margin.

With one plan per case, accessibility counts the plans that reached; the paper's N, the number
of distinct trajectory solutions from several attempts, is in :mod:`ergo.solutions`. The reach margin tells how
much reach a person had to spare: the radius of the effector's reach envelope (with the task's
active joints) minus the distance from the envelope's centre to the target; negative means the
target lies beyond that person's reach altogether.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_array, fail, frozen_array
from kinematics.model import ArticulatedModel
from kinematics.planning import PlanResult, PlanStatus, reach_radius

# Each model's reach envelopes (_envelope), weakly by model, at most this many per model.
_KEPT_PER_MODEL = 64


@dataclass(frozen=True)
class Accessibility:
    """N = ``reached`` of ``total`` plans; ``statuses`` counts every PlanStatus value."""

    reached: int
    total: int
    fraction: float
    statuses: dict


def accessibility(results: Sequence[PlanResult]) -> Accessibility:
    """Count the plans that reached their target."""
    results = list(results)
    for r in results:
        if not isinstance(r, PlanResult):
            raise fail("results", r, "expected PlanResult objects")
    n = sum(r.status is PlanStatus.REACHED for r in results)
    counts = Counter(r.status.value for r in results)
    return Accessibility(reached=n, total=len(results), fraction=n / len(results) if results else 0.0,
                         statuses=dict(sorted(counts.items())))


def reach_margin(model: ArticulatedModel, effector: str, active: Sequence[int], q: ArrayLike,
                 target: ArrayLike) -> float:
    """Spare reach [m]: envelope radius minus the distance from its centre to the target.

    Parameters
    ----------
    model : ArticulatedModel; effector : effector name
    active : joint indices that may move; q : (n,) posture fixing the other joints [rad]
    target : (3,) [m]

    Returns
    -------
    float [m]; +inf when an active prismatic joint leaves the envelope unbounded.
    """
    target = check_finite_array("target", target, (3,))
    q = model.tree.check_q(q, "q")[0]
    envelope = _envelope(model, effector, tuple(int(j) for j in active), q)
    if envelope is None:
        return float("inf")
    centre, radius = envelope
    return float(radius - np.linalg.norm(target - centre))


def _envelope(model: ArticulatedModel, effector: str, active: tuple, q: np.ndarray) -> tuple | None:
    """``reach_radius``, kept by the model by effector, active joints and the posture's
    bits: a study's cases start from a few home postures, so the same envelope was measured for
    every case of every design."""
    kept = model.derived("ergo.accessibility.envelopes", dict)
    key = (effector, active, q.tobytes())
    if key not in kept:
        if len(kept) >= _KEPT_PER_MODEL:        # many postures (a caller's sweep): start afresh
            kept.clear()
        got = reach_radius(model, effector, active, q)
        kept[key] = None if got is None else (frozen_array(got[0], float), got[1])
    return kept[key]
