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

from kinematics.model.fk_kernels import _joint_frame
from kinematics.scene.collision_kernels import NON_FINITE, screen_moved


@numba.njit(cache=True, nogil=True)
def screen_over_moved(S: np.ndarray, C: np.ndarray, theta: np.ndarray, d: np.ndarray, revolute: np.ndarray,
                      parents: np.ndarray, Q: np.ndarray, start: int, build: np.ndarray, moved: np.ndarray,
                      shape_f: np.ndarray, shape_i: np.ndarray, local: np.ndarray, parts: np.ndarray,
                      part_kind: np.ndarray, part_f: np.ndarray, prism_v: np.ndarray, mesh_t: np.ndarray,
                      mesh_c: np.ndarray, spairs: np.ndarray, free_above: float, hit_below: float, reach: float,
                      exact: bool, out: np.ndarray, R_out: np.ndarray, t_out: np.ndarray,
                      verdict: np.ndarray) -> int:  # pragma: no cover - compiled
    """:func:`kinematics.scene.collision_kernels.screen_many_moved` of the postures Q[start:]
    (N, n), whose frames are those in the scratch S (1, n+1, 4, 4; on entry one collision-free
    posture's, or what a previous call left, which differs from them only in ``build``) with
    the joints ``build`` (n,) built for the row, in S, as each row is screened: bitwise the
    frames of :func:`kinematics.model.fk_kernels.fk_over`.

    ``moved`` (S,) bool: the shapes on a built frame. ``verdict[i]`` gets row i's answer. The
    loop ends after a row left to FCL (its pairs and poses in ``out``, ``R_out``, ``t_out``) or
    a NON_FINITE one. Returns the index after the last row screened.
    """
    N, n = Q.shape
    for i in range(start, N):
        for j in range(n):
            if build[j]:
                _joint_frame(S, 0, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])
        v = screen_moved(S, 0, moved, shape_f, shape_i, local, parts, part_kind, part_f, prism_v, mesh_t, mesh_c,
                         spairs, free_above, hit_below, reach, exact, out, R_out, t_out)
        verdict[i] = v
        if v == NON_FINITE or v > 0:
            return i + 1
    return N
