"""Small motion helpers the agents share: a joint-space segment in steps of at most dq, its
longest prefix the planner would accept, and a path with its detours cut."""

from __future__ import annotations

import math

import numpy as np

from kinematics.model import ArticulatedModel
from kinematics.planning.contracts import PlannerState
from kinematics.scene.collision import CollisionChecker

SHORTCUT_TRIES = 8       # later postures tried for each straight move of a shortcut path


def interpolate(q0: np.ndarray, q1: np.ndarray, dq: float) -> np.ndarray:
    """Postures from q0 (excluded) to q1 (included), no joint moving more than dq per step.

    Parameters
    ----------
    q0, q1 : (n,) float, the ends of the segment [rad]
    dq : float, the longest step of any joint [rad]

    Returns
    -------
    (k, n) float, k >= 1 [rad]
    """
    span = float(np.max(np.abs(q1 - q0))) if len(q0) else 0.0
    k = max(1, math.ceil(span / dq - 1e-9))
    s = np.arange(1, k + 1)[:, None] / k
    return q0 + s * (q1 - q0)


def free_prefix(state: PlannerState, Q: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """The longest prefix of Q (k, n), moving on from ``start`` (default the current posture),
    that stays within limits and collision-free, motions between the postures included."""
    if len(Q) == 0:
        return Q
    return Q[: state.reachable_prefix(Q, start)]


def segment(q0: np.ndarray, q1: np.ndarray, step: float) -> np.ndarray:
    """:func:`interpolate`, its last posture exactly q1 (a posture predicted is the one kept)."""
    out = interpolate(q0, q1, step)
    out[-1] = q1
    return out


def shortcut(model: ArticulatedModel, checker: CollisionChecker, path: np.ndarray, step: float) -> np.ndarray:
    """The path (M, n) with its detours cut, the same every time: from each posture, a straight
    move to the farthest of SHORTCUT_TRIES later postures (its end first) that is collision-free
    (``checker`` on ``model.fk``), in steps of at most ``step`` [rad]. A person moves straight
    where they can: the motion scored, and the way compared with another, should not be a
    planner's wandering. The ends stay; the plan's own steps are kept where nothing is free."""
    path = np.asarray(path, dtype=float)
    out, i, M = [path[:1]], 0, len(path)
    while i < M - 1:
        later = np.unique(np.linspace(i + 1, M - 1, min(M - 1 - i, SHORTCUT_TRIES)).round().astype(int))[::-1]
        for j in later:
            seg = segment(path[i], path[j], step) if j > i + 1 else path[j:j + 1]
            if j == i + 1 or not checker.check(model.fk(seg)).in_collision.any():
                out.append(seg)
                i = int(j)
                break
    return np.vstack(out)
