"""Compiled (numba) pieces of the planner's hot path: the objective D on a batch of frames, and
D of a step's candidates without their full FK.

numba reads module globals as compile-time constants, so the term codes below are free in the
kernel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import ZERO, TreeArrays, frame_of, joint_frame
from kinematics.scene.collision_kernels import PROVEN_HIT, SceneArrays, screen

TERM_REACH, TERM_GAZE = 0, 1


class ObjectiveArrays(NamedTuple):
    """An objective's terms as the kernels read them, built once by
    :class:`kinematics.planning.objective.Objective` (``Objective.arrays``).

    kind (m,) int64 TERM_* codes; frame (m,) int64 each effector's frame; offset, direction,
    target (m, 3) the effector's point and line of sight in its frame and the term's target;
    weights (m,); need (n,) bool, joint j moves a frame a term reads.
    """

    kind: np.ndarray
    frame: np.ndarray
    offset: np.ndarray
    direction: np.ndarray
    target: np.ndarray
    weights: np.ndarray
    need: np.ndarray


class CandidateBuffers(NamedTuple):
    """The scratch of a step's candidates, built once per plan (n joints, 2n candidates):
    scratch (1, n+1, 4, 4) frames; keep, D (2n,) the kept candidates and their D; order,
    D_sorted (2n,) the kept ones in order of D and their D."""

    scratch: np.ndarray
    keep: np.ndarray
    D: np.ndarray
    order: np.ndarray
    D_sorted: np.ndarray


def candidate_buffers(n: int) -> CandidateBuffers:
    """The :class:`CandidateBuffers` of a tree of n joints."""
    return CandidateBuffers(np.empty((1, n + 1, 4, 4)), np.empty(2 * n, dtype=np.int64), np.empty(2 * n),
                            np.empty(2 * n, dtype=np.int64), np.empty(2 * n))


@njit(cache=True, nogil=True)
def _term_errors_into(T: np.ndarray, k: int, kind: np.ndarray, frame: np.ndarray, offset: np.ndarray,
                      direction: np.ndarray, target: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """The errors of frame set T[k] into out (n_terms,); see :func:`term_errors`."""
    for i in range(kind.shape[0]):
        F = T[k, frame[i]]
        o = offset[i]
        px = F[0, 0] * o[0] + F[0, 1] * o[1] + F[0, 2] * o[2] + F[0, 3]
        py = F[1, 0] * o[0] + F[1, 1] * o[1] + F[1, 2] * o[2] + F[1, 3]
        pz = F[2, 0] * o[0] + F[2, 1] * o[1] + F[2, 2] * o[2] + F[2, 3]
        tx, ty, tz = target[i, 0] - px, target[i, 1] - py, target[i, 2] - pz
        if kind[i] == TERM_REACH:
            out[i] = math.sqrt(tx * tx + ty * ty + tz * tz)
        else:
            d = direction[i]
            sx = F[0, 0] * d[0] + F[0, 1] * d[1] + F[0, 2] * d[2]
            sy = F[1, 0] * d[0] + F[1, 1] * d[1] + F[1, 2] * d[2]
            sz = F[2, 0] * d[0] + F[2, 1] * d[1] + F[2, 2] * d[2]
            cos = (sx * tx + sy * ty + sz * tz) / max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-12)
            out[i] = math.acos(min(max(cos, -1.0), 1.0))


@njit(cache=True, nogil=True)
def _weighted(e: np.ndarray, weights: np.ndarray) -> float:  # pragma: no cover - compiled
    s = 0.0
    for i in range(e.shape[0]):
        s += weights[i] * e[i]
    return s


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
        _term_errors_into(T, k, kind, frame, offset, direction, target, out[k])
    return out


@njit(cache=True, nogil=True)
def weighted_sum(E: np.ndarray, weights: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """D = sum_i w_i e_i of each row of E (K, n_terms); (K,)."""
    K = E.shape[0]
    D = np.empty(K)
    for k in range(K):
        D[k] = _weighted(E[k], weights)
    return D


@njit(cache=True, nogil=True)
def joint_terms(q: np.ndarray, tree: TreeArrays, cs: np.ndarray) -> None:  # pragma: no cover - compiled
    """cs[j] = (cos, sin, offset) of joint j at q, as :func:`joint_frame` computes them."""
    theta, d, revolute = tree.theta, tree.d, tree.revolute
    for j in range(q.shape[0]):
        joint_term(q[j], theta[j], d[j], revolute[j], cs[j])


@njit(cache=True, nogil=True, inline="always")
def joint_term(qj: float, theta: float, d: float, revolute: bool, out: np.ndarray) -> None:  # pragma: no cover
    th = theta + qj if revolute else theta
    out[0], out[1] = math.cos(th), math.sin(th)
    out[2] = d if revolute else d + qj


@njit(cache=True, nogil=True, inline="always")
def moved_frame(T: np.ndarray, i: int, j: int, a: int, parents: np.ndarray, C: np.ndarray, cs: np.ndarray,
                ca: np.ndarray) -> None:  # pragma: no cover - compiled
    """Frame j of T[i] from its parent's: joint a's moved terms ``ca``, the others' kept in cs
    (scalars read one by one: a row view per frame would cost more than the frame)."""
    if j == a:
        frame_of(T, i, parents[j] + 1, j + 1, C[j], ca[0], ca[1], ca[2])
    else:
        frame_of(T, i, parents[j] + 1, j + 1, C[j], cs[j, 0], cs[j, 1], cs[j, 2])


@njit(cache=True, nogil=True, inline="always")
def copy_frame(dst: np.ndarray, i: int, src: np.ndarray, j: int) -> None:  # pragma: no cover - compiled
    """dst[i, j] = src[j], element by element (cheaper than numba's sub-array assignment)."""
    for r in range(4):
        for c in range(4):
            dst[i, j, r, c] = src[j, r, c]


@njit(cache=True, nogil=True)
def candidate_distances(T0: np.ndarray, q: np.ndarray, joints: np.ndarray, deltas: np.ndarray, tree: TreeArrays,
                        ob: ObjectiveArrays, buf: CandidateBuffers) -> int:  # pragma: no cover - compiled
    """D of each candidate within the joint limits, without building its other frames.

    Candidate k moves joint ``joints[k]`` of q by ``deltas[k]``; those with the moved value
    outside the tree's limits are dropped. ``buf.keep[:count]`` gets the kept candidates' indices
    and ``buf.D[:count]`` their D; returns count. Only the frames the terms read (``ob.need[j]``:
    joint j moves a term's frame) are recomputed, in ``buf.scratch`` (1, n+1, 4, 4), with the
    FK's own routine, so D is bitwise that of :func:`term_errors` on the full candidate FK.
    """
    cs = np.empty((q.shape[0], 3))
    joint_terms(q, tree, cs)
    return kept_candidate_distances(T0, q, cs, joints, deltas, tree, ob, buf, np.empty(3), np.empty(ob.kind.shape[0]))


@njit(cache=True, nogil=True)
def kept_candidate_distances(T0: np.ndarray, q: np.ndarray, cs: np.ndarray, joints: np.ndarray, deltas: np.ndarray,
                             tree: TreeArrays, ob: ObjectiveArrays, buf: CandidateBuffers, ca: np.ndarray,
                             e: np.ndarray) -> int:  # pragma: no cover - compiled
    """:func:`candidate_distances` given the joint terms of q (``cs``, :func:`joint_terms`): only
    the moved joint's cos and sin are computed per candidate (``ca``, ``e``: scratch of 3 and
    of the terms), the frames restored element by element; the same bits."""
    lo, hi, C, theta, d, revolute = tree.lo, tree.hi, tree.const, tree.theta, tree.d, tree.revolute
    parents, moves = tree.parents, tree.moves
    need, kind, frame, offset, direction, target = ob.need, ob.kind, ob.frame, ob.offset, ob.direction, ob.target
    weights, scratch, keep, D = ob.weights, buf.scratch, buf.keep, buf.D
    n = q.shape[0]
    scratch[0] = T0
    _term_errors_into(scratch, ZERO, kind, frame, offset, direction, target, e)
    d0 = _weighted(e, weights)
    count = 0
    for k in range(joints.shape[0]):
        a = joints[k]
        v = q[a] + deltas[k]
        if not (v >= lo[a] and v <= hi[a]):
            continue
        if need[a]:
            joint_term(v, theta[a], d[a], revolute[a], ca)
            for j in range(a, n):
                if moves[a, j] and need[j]:
                    moved_frame(scratch, 0, j, a, parents, C, cs, ca)
            _term_errors_into(scratch, ZERO, kind, frame, offset, direction, target, e)
            D[count] = _weighted(e, weights)
            for j in range(a, n):
                if moves[a, j] and need[j]:
                    copy_frame(scratch, 0, T0, j + 1)
        else:
            D[count] = d0
        keep[count] = k
        count += 1
    return count


@njit(cache=True, nogil=True)
def moved_frames(T0: np.ndarray, q: np.ndarray, joint: int, delta: float, tree: TreeArrays,
                 Tout: np.ndarray) -> None:  # pragma: no cover - compiled
    """The frames of q with ``joint`` moved by ``delta`` into Tout (1, n+1, 4, 4), from q's frames
    T0, recomputing only those the joint carries, as :func:`fk_candidates` builds them."""
    C, theta, d, revolute, parents, moves = tree.const, tree.theta, tree.d, tree.revolute, tree.parents, tree.moves
    Tout[0] = T0
    for j in range(joint, q.shape[0]):
        if moves[joint, j]:
            qj = q[j] + delta if j == joint else q[j]
            joint_frame(Tout, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], qj, revolute[j])


@njit(cache=True, nogil=True)
def screen_in_order(T0: np.ndarray, q: np.ndarray, joints: np.ndarray, deltas: np.ndarray, order: np.ndarray,
                    start: int, tree: TreeArrays, Tout: np.ndarray,
                    sc: SceneArrays) -> tuple[int, int]:  # pragma: no cover - compiled
    """Build and screen the candidates ``order[start], order[start + 1], ...`` one at a time.

    Each candidate's frames go into ``Tout`` (1, n+1, 4, 4) as :func:`fk_candidates` builds
    them; ``sc`` is the checker's, as
    :func:`kinematics.scene.collision_kernels.screen` reads it. Stops at the first candidate the
    screening does not prove in collision and returns (its position in ``order``, its verdict:
    0 free, rows for FCL, or NON_FINITE); (len(order), PROVEN_HIT) when every one collides.
    """
    for pos in range(start, order.shape[0]):
        k = order[pos]
        moved_frames(T0, q, joints[k], deltas[k], tree, Tout)
        v = screen(Tout, ZERO, sc)
        if v != PROVEN_HIT:
            return pos, v
    return order.shape[0], PROVEN_HIT


@njit(cache=True, nogil=True)
def screen_motion(T0: np.ndarray, q: np.ndarray, joint: int, between: np.ndarray, start: int, tree: TreeArrays,
                  Tout: np.ndarray, sc: SceneArrays) -> tuple[int, int]:  # pragma: no cover - compiled
    """Screen the postures on the way of one joint's move: q with ``joint`` moved by
    ``between[start]``, ``between[start + 1]``, ... (frames in ``Tout`` as :func:`fk_candidates`
    builds them). Stops at the first that the screening does not prove free: (its index, its
    verdict: PROVEN_HIT, rows for FCL, or NON_FINITE); (len(between), 0) when all are free."""
    for i in range(start, between.shape[0]):
        moved_frames(T0, q, joint, between[i], tree, Tout)
        v = screen(Tout, ZERO, sc)
        if v != 0:
            return i, v
    return between.shape[0], 0
