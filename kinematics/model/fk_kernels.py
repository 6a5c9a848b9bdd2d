"""Compiled forward-kinematics kernels (numba) shared by ``KinematicTree`` and the planner.

Both kernels build every joint frame with the same inner routine, so frames computed by the
full FK and by the incremental candidate FK are bitwise identical; the planner relies on that
to make the same choice as a plain reference that recomputes everything.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

# Constants a kernel passes to another kernel. A literal 0 or True is typed Literal[int](0) or
# Literal[bool](True), and numba compiles the callee once more for it beside the int64 or bool of
# its other callers; these are typed int64 and bool, so each callee compiles once (issue 25: the
# first run compiles every kernel).
ZERO = np.int64(0)
NO = np.bool_(False)
YES = np.bool_(True)


class TreeArrays(NamedTuple):
    """A kinematic tree's constants as the kernels read them, built once by the tree
    (``KinematicTree.arrays``), every field read-only and C-contiguous.

    base (4, 4) world pose of frame 0; const (n, 4, 4) each joint's constant MDH transform;
    theta, d (n,) its MDH theta and d; revolute (n,) bool; parents (n,) intp (-1 the base);
    moves (n, n) bool, joint a carries the frame of joint j; lo, hi (n,) the joint limits.
    """

    base: np.ndarray
    const: np.ndarray
    theta: np.ndarray
    d: np.ndarray
    revolute: np.ndarray
    parents: np.ndarray
    moves: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


@njit(cache=True, nogil=True)
def joint_frame(T: np.ndarray, i: int, p: int, o: int, C: np.ndarray, theta: float, d: float, q: float,
                revolute: bool) -> None:
    """T[i, o] = T[i, p] @ C @ Rz(theta + q) @ Tz(d) (revolute) or ... Rz(theta) @ Tz(d + q)."""
    th = theta + q if revolute else theta
    dd = d if revolute else d + q
    frame_of(T, i, p, o, C, math.cos(th), math.sin(th), dd)


@njit(cache=True, nogil=True, inline="always")     # inlined: a call per frame would cost more than it
def frame_of(T: np.ndarray, i: int, p: int, o: int, C: np.ndarray, c: float, s: float, dd: float) -> None:
    """T[i, o] = T[i, p] @ C @ Rz(th) @ Tz(dd) given c = cos(th), s = sin(th): the arithmetic of
    :func:`joint_frame`, for callers that keep a fixed joint's cos and sin."""
    # L = C @ Rz(th) Tz(dd): only two columns of C mix (rows 0..2; row 3 is 0 0 0 1).
    l00 = C[0, 0] * c + C[0, 1] * s
    l10 = C[1, 0] * c + C[1, 1] * s
    l20 = C[2, 0] * c + C[2, 1] * s
    l01 = C[0, 1] * c - C[0, 0] * s
    l11 = C[1, 1] * c - C[1, 0] * s
    l21 = C[2, 1] * c - C[2, 0] * s
    l02, l12, l22 = C[0, 2], C[1, 2], C[2, 2]
    l03 = C[0, 2] * dd + C[0, 3]
    l13 = C[1, 2] * dd + C[1, 3]
    l23 = C[2, 2] * dd + C[2, 3]
    for r in range(3):
        p0, p1, p2 = T[i, p, r, 0], T[i, p, r, 1], T[i, p, r, 2]
        T[i, o, r, 0] = p0 * l00 + p1 * l10 + p2 * l20
        T[i, o, r, 1] = p0 * l01 + p1 * l11 + p2 * l21
        T[i, o, r, 2] = p0 * l02 + p1 * l12 + p2 * l22
        T[i, o, r, 3] = p0 * l03 + p1 * l13 + p2 * l23 + T[i, p, r, 3]
    T[i, o, 3, 0] = 0.0
    T[i, o, 3, 1] = 0.0
    T[i, o, 3, 2] = 0.0
    T[i, o, 3, 3] = 1.0


@njit(cache=True, nogil=True)
def fk_batch(tree: TreeArrays, Q: np.ndarray) -> np.ndarray:
    """Frames (N, n+1, 4, 4) of every configuration in Q (N, n)."""
    base, C, theta, d, revolute, parents = tree.base, tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    N, n = Q.shape
    T = np.empty((N, n + 1, 4, 4))
    for i in range(N):
        T[i, 0] = base
        for j in range(n):
            joint_frame(T, i, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])
    return T


@njit(cache=True, nogil=True)
def fk_candidates(T0: np.ndarray, q: np.ndarray, joints: np.ndarray, deltas: np.ndarray,
                  tree: TreeArrays) -> np.ndarray:
    """Frames of the postures ``q`` with joint ``joints[k]`` moved by ``deltas[k]``.

    T0 (n+1, 4, 4) are the frames of q; only the frames that the moved joint carries
    (``moves[joint, j]``) are recomputed. Returns (K, n+1, 4, 4).
    """
    C, theta, d, revolute, parents, moves = tree.const, tree.theta, tree.d, tree.revolute, tree.parents, tree.moves
    K = joints.shape[0]
    n = q.shape[0]
    T = np.empty((K, n + 1, 4, 4))
    for k in range(K):
        T[k] = T0
        a = joints[k]
        for j in range(a, n):
            if moves[a, j]:
                qj = q[j] + deltas[k] if j == a else q[j]
                joint_frame(T, k, parents[j] + 1, j + 1, C[j], theta[j], d[j], qj, revolute[j])
    return T


@njit(cache=True, nogil=True)
def fk_masked(tree: TreeArrays, Q: np.ndarray, build: np.ndarray, T: np.ndarray) -> None:
    """Writes into T (N, n+1, 4, 4) the base and the frames of the joints with ``build[j]``.

    The frames a built one hangs from must be in T already (built now or before), so a first
    call with the joints a caller reads (an effector's ancestors) and a later one with the rest
    give frames bitwise equal to :func:`fk_batch`'s: each is the same :func:`joint_frame`.
    """
    base, C, theta, d, revolute, parents = tree.base, tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    N, n = Q.shape
    for i in range(N):
        T[i, 0] = base
        for j in range(n):
            if build[j]:
                joint_frame(T, i, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])


@njit(cache=True, nogil=True)
def fk_over(T0: np.ndarray, tree: TreeArrays, Q: np.ndarray, build: np.ndarray, T: np.ndarray) -> None:
    """T[i] (N, n+1, 4, 4) = the frames T0 (n+1, 4, 4) with those of the joints ``build[j]``
    built for Q[i]: for postures that differ from T0's only in the built joints (and the
    joints they carry), bitwise :func:`fk_batch`'s."""
    C, theta, d, revolute, parents = tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    N, n = Q.shape
    for i in range(N):
        T[i, 0] = T0[0]
        for j in range(n):
            if build[j]:
                joint_frame(T, i, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])
            else:
                T[i, j + 1] = T0[j + 1]


@njit(cache=True, nogil=True)
def frame_over(T0: np.ndarray, tree: TreeArrays, Q: np.ndarray, build: np.ndarray, frame: int,
               out: np.ndarray) -> None:
    """out[i] (N, 4, 4) = frame ``frame`` of :func:`fk_over`'s T[i], built in one scratch set of
    frames (``build`` must hold the joints the frame hangs from that differ from T0's)."""
    C, theta, d, revolute, parents = tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    N, n = Q.shape
    S = np.empty((1, n + 1, 4, 4))
    S[0] = T0
    for i in range(N):
        for j in range(n):
            if build[j]:
                joint_frame(S, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], Q[i, j], revolute[j])
        out[i] = S[0, frame]
