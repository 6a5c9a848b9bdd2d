"""The postures an agent hands back, checked in order in one compiled loop.

:func:`scan_postures` builds each posture of a segment (or each posture on the way between two
of them, at the motion resolution) with the FK's own arithmetic and screens it, stopping at the
first one the screening does not prove free; the planner's FCL judges that one and the scan goes
on. It answers where :meth:`kinematics.planning.soo._Search.free_motion_prefix` stops, without
building or checking the postures after the first blocked one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import ZERO, TreeArrays, joint_frame
from kinematics.scene.collision_kernels import PROVEN_HIT, SceneArrays, screen


@njit(cache=True, nogil=True)
def motion_steps(Q: np.ndarray, q0: np.ndarray, res: float) -> np.ndarray:  # pragma: no cover - compiled
    """(N,) the number of motion steps to each posture of Q from the one before (q0 first):
    ceil(span / res - 1e-9), at least 1, span the largest joint change (the planner's rule)."""
    N, n = Q.shape
    k = np.empty(N, dtype=np.int64)
    for i in range(N):
        span = 0.0
        for j in range(n):
            prev = q0[j] if i == 0 else Q[i - 1, j]
            span = max(span, abs(Q[i, j] - prev))
        k[i] = max(1, math.ceil(span / res - 1e-9))
    return k


@njit(cache=True, nogil=True)
def scan_postures(Q: np.ndarray, q0: np.ndarray, k: np.ndarray, tree: TreeArrays, Tbuf: np.ndarray, motions: bool,
                  i0: int, j0: int, pending: int, sc: SceneArrays) -> tuple[int, int, int]:  # pragma: no cover
    """The first posture of a scan that is not proven free: (i, j, verdict).

    Not ``motions``: the postures Q[i], i from i0; outside the tree's joint limits is PROVEN_HIT. With
    ``motions``: the postures between Q[i - 1] (q0 for i = 0) and Q[i], the j-th of k[i] - 1 at
    prev + (j / k[i]) (Q[i] - prev), as the planner interpolates them, from (i0, j0). The
    verdict is PROVEN_HIT, rows for FCL (then ``Tbuf[0]`` holds its frames and the checker's
    buffers, ``sc``'s, its rows) or NON_FINITE; (len(Q), 0, 0) when all are free. ``pending``: FCL's answer
    for the posture (i0, j0) a previous call stopped at (1 collides: stop there; 0 free: go on
    after it; -1: none).
    """
    lo, hi, base, C, theta, d = tree.lo, tree.hi, tree.base, tree.const, tree.theta, tree.d
    revolute, parents = tree.revolute, tree.parents
    N, n = Q.shape
    x = np.empty(n)
    i, j = i0, j0
    if pending == 1:
        return i, j, PROVEN_HIT
    if pending == 0:
        j += 1                                   # go on after the posture FCL found free
    while i < N:
        stop = k[i] if motions else 1            # motions: j = 1 .. k[i] - 1; postures: j = 0
        if motions and j < 1:
            j = 1
        while j < stop:
            if motions:
                f = j / k[i]
                for c in range(n):
                    prev = q0[c] if i == 0 else Q[i - 1, c]
                    x[c] = prev + f * (Q[i, c] - prev)
            else:
                for c in range(n):
                    x[c] = Q[i, c]
                    if not (x[c] >= lo[c] and x[c] <= hi[c]):
                        return i, 0, PROVEN_HIT
            Tbuf[0, 0] = base
            for c in range(n):
                joint_frame(Tbuf, ZERO, parents[c] + 1, c + 1, C[c], theta[c], d[c], x[c], revolute[c])
            v = screen(Tbuf, ZERO, sc)
            if v != 0:
                return i, j, v
            j += 1
        i += 1
        j = 0
    return N, 0, 0
