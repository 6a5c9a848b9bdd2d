"""Which pair stands in the way: the (body shape, obstacle) a failed plan names.

An ``invalid_start`` names a pair its start posture collides with; a ``no_path`` names the pair
that blocked the closest posture the plan found: from there, the steps that would have brought
the effector nearer its target (one active joint by 1, 2 and 4 planner steps, in order of the
objective D they reach) are checked in turn, and the first in collision gives its pair. Both
are asked only once a plan has failed, with every pair sent to FCL
(``CollisionChecker.colliding_pairs``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinematics.model import ArticulatedModel
from kinematics.planning.contracts import ScreeningChecker
from kinematics.planning.objective import Objective

STEP_MULTIPLES = (1.0, 2.0, 4.0)   # how far the blocked steps look, in planner steps


def start_pair(model: ArticulatedModel, checker: ScreeningChecker, q: np.ndarray) -> tuple[str, str] | None:
    """The first (body shape, obstacle) pair posture q (n,) collides with, None when it is free."""
    pairs = checker.colliding_pairs(model.fk(np.asarray(q, dtype=float)[None]))
    return pairs[0] if pairs else None


def blocking_pair(model: ArticulatedModel, checker: ScreeningChecker, terms: Sequence, q: np.ndarray,
                  active: Sequence[int], step: float) -> tuple[str, str] | None:
    """The pair that blocks posture q (n,) on its way to the objective ``terms``: the first
    colliding pair of the first step (joint in ``active``, by ``step`` times STEP_MULTIPLES,
    within the joint limits) that lowers D, taken in order of D; None when no such step
    collides (the plan stopped for another reason: limits, a motion between free postures)."""
    tree = model.tree
    q = np.asarray(q, dtype=float)
    act = np.asarray(sorted(active), dtype=np.int64)
    deltas = np.array([sign * m * step for m in STEP_MULTIPLES for sign in (1.0, -1.0)])
    Q = np.repeat(q[None], len(act) * len(deltas), axis=0)
    Q[np.arange(len(Q)), np.repeat(act, len(deltas))] += np.tile(deltas, len(act))
    Q = Q[tree.within_limits(Q)]
    if not len(Q):
        return None
    objective = Objective(model, tuple(terms))
    D0 = objective.distances(tree.fk(q[None]))[0]
    T = tree.fk(Q)
    D = objective.distances(T)
    nearer = [int(k) for k in np.argsort(D, kind="stable") if D[k] < D0]
    if not nearer:
        return None
    hit = checker.check(T[nearer]).in_collision
    for k, blocked in zip(nearer, hit, strict=True):
        if blocked:
            pairs = checker.colliding_pairs(T[k])
            if pairs:
                return pairs[0]
    return None
