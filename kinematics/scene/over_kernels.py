"""The compiled screening of postures built over a collision-free posture's frames, as they are built.

The planner's goal candidates differ from the start posture only in the active joints, and most of
them collide (the IK solutions and the postures drawn around them press the hand against what
it reaches into). :func:`screen_over_moved` builds each candidate's frames in a one-row scratch
(only the frames an active joint carries; the others stay the start's) and screens it at once
(:func:`kinematics.scene.collision_kernels.screen_moved`): no (N, n+1, 4, 4) array of every
candidate's frames is written out, and the frames a row reads are still in cache.
"""

from __future__ import annotations

import numba
import numpy as np

from kinematics.model.fk_kernels import ZERO, TreeArrays, joint_frame
from kinematics.scene.collision_kernels import NON_FINITE, SceneArrays, screen_moved


@numba.njit(cache=True, nogil=True)
def screen_over_moved(S: np.ndarray, tree: TreeArrays, Q: np.ndarray, start: int, build: np.ndarray,
                      moved: np.ndarray, sc: SceneArrays, verdict: np.ndarray) -> int:  # pragma: no cover - compiled
    """:func:`kinematics.scene.collision_kernels.screen_many_moved` of the postures Q[start:]
    (N, n), whose frames are those in the scratch S (1, n+1, 4, 4; on entry one collision-free
    posture's, or what a previous call left, which differs from them only in ``build``) with
    the joints ``build`` (n,) built for the row, in S, as each row is screened: bitwise the
    frames of :func:`kinematics.model.fk_kernels.fk_over`.

    ``moved`` (S,) bool: the shapes on a built frame. ``verdict[i]`` gets row i's answer. The
    loop ends after a row left to FCL (its pairs and poses in ``sc``'s buffers) or
    a NON_FINITE one. Returns the index after the last row screened.
    """
    C, theta, d, revolute, parents = tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    N, n = Q.shape
    for i in range(start, N):
        for j in range(n):
            if build[j]:
                joint_frame(S, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])
        v = screen_moved(S, 0, moved, sc)
        verdict[i] = v
        if v == NON_FINITE or v > 0:
            return i + 1
    return N
