"""Compiled (numba) pieces of the planner's hot path: the objective D on a batch of frames.

numba reads module globals as compile-time constants, so the term codes below are free in the
kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TERM_REACH, TERM_GAZE = 0, 1


@njit(cache=True, nogil=True)
def term_errors(T: np.ndarray, kind: np.ndarray, frame: np.ndarray, offset: np.ndarray, direction: np.ndarray,
                target: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Unweighted error of each term in each frame set; T (K, n+1, 4, 4) -> (K, n_terms).

    A reach term's error is ||p - target|| [m], p the effector's point (frame ``frame[i]``,
    ``offset[i]`` in it); a gaze term's is the angle between the effector's ``direction[i]``
    and the direction from p to the target [rad].
    """
    K, m = T.shape[0], kind.shape[0]
    out = np.empty((K, m))
    for k in range(K):
        for i in range(m):
            F = T[k, frame[i]]
            o = offset[i]
            px = F[0, 0] * o[0] + F[0, 1] * o[1] + F[0, 2] * o[2] + F[0, 3]
            py = F[1, 0] * o[0] + F[1, 1] * o[1] + F[1, 2] * o[2] + F[1, 3]
            pz = F[2, 0] * o[0] + F[2, 1] * o[1] + F[2, 2] * o[2] + F[2, 3]
            tx, ty, tz = target[i, 0] - px, target[i, 1] - py, target[i, 2] - pz
            if kind[i] == TERM_REACH:
                out[k, i] = math.sqrt(tx * tx + ty * ty + tz * tz)
            else:
                d = direction[i]
                sx = F[0, 0] * d[0] + F[0, 1] * d[1] + F[0, 2] * d[2]
                sy = F[1, 0] * d[0] + F[1, 1] * d[1] + F[1, 2] * d[2]
                sz = F[2, 0] * d[0] + F[2, 1] * d[1] + F[2, 2] * d[2]
                cos = (sx * tx + sy * ty + sz * tz) / max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-12)
                out[k, i] = math.acos(min(max(cos, -1.0), 1.0))
    return out


@njit(cache=True, nogil=True)
def weighted_sum(E: np.ndarray, weights: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """D = sum_i w_i e_i of each row of E (K, n_terms); (K,)."""
    K, m = E.shape
    D = np.empty(K)
    for k in range(K):
        s = 0.0
        for i in range(m):
            s += weights[i] * E[k, i]
        D[k] = s
    return D
