"""Compiled (numba) position IK from many starts: damped least squares within the joint limits.

Each start is solved on its own in one compiled loop (FK of the effector's chain, its point
Jacobian, one 3x3 solve per iteration), so many starts cost microseconds each and the reach
test can stop at the first start that reaches.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import ZERO, TreeArrays, joint_frame


class IKChain(NamedTuple):
    """What the IK moves and reaches with: act (m,) int64 the active joints, alo, ahi (m,) their
    limits, moves_frame (n,) bool the joints that move the effector's frame, chain those joints
    (parents first, int64), frame the effector's frame, offset (3,) its point in that frame."""

    act: np.ndarray
    alo: np.ndarray
    ahi: np.ndarray
    moves_frame: np.ndarray
    chain: np.ndarray
    frame: int
    offset: np.ndarray


class DLSParams(NamedTuple):
    """The damped least squares' iterations per start, damping bias, step cap (infinity norm),
    and the step and error below which a start stops."""

    iterations: int
    bias: float
    max_step: float
    still: float
    done: float


@njit(cache=True, nogil=True)
def _chain_point(T, q, chain, tree, frame, offset, p):
    """The frames of ``chain`` (the joints that move ``frame``, parents first) for posture q into
    T (1, n+1, 4, 4), and the world point ``offset`` of ``frame`` into p (3,)."""
    C, theta, d, revolute, parents = tree.const, tree.theta, tree.d, tree.revolute, tree.parents
    T[0, 0] = tree.base
    for j in chain:
        joint_frame(T, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], q[j], revolute[j])
    F = T[0, frame]
    for r in range(3):
        p[r] = F[r, 0] * offset[0] + F[r, 1] * offset[1] + F[r, 2] * offset[2] + F[r, 3]


@njit(cache=True, nogil=True)
def dls_ik(Q: np.ndarray, aims: np.ndarray, target: np.ndarray, tol: float, first: bool, ch: IKChain,
           tree: TreeArrays, prm: DLSParams) -> int:  # pragma: no cover - compiled
    """Damped least-squares IK of every row of Q (K, n) toward aims (K, 3), in place.

    Each iteration moves the active joints ``act`` (limits lo, hi) by
    dq = J^T (J J^T + (|e|^2 / 2 + bias) I)^-1 e, e = aim - effector point, J its point Jacobian
    over ``act`` (column zero for a joint that does not move the frame, ``moves_frame``): the
    Levenberg-Marquardt step (J^T J + lambda I)^-1 J^T e written through its 3x3 dual. The step
    is capped at max_step (infinity norm), the result clipped into the limits; a start stops
    after the iteration whose step was below ``still`` or whose error was below ``done``.

    ``first``: stop after the first start whose result lies within tol of ``target`` and return
    its index; otherwise (or when none does) solve every start and return K. ``ch``: the active
    joints (lo, hi: ``ch.alo``, ``ch.ahi``), ``moves_frame``, the chain and the effector;
    ``prm``: iterations, bias, max_step, still and done.
    """
    act, lo, hi, moves_frame, chain = ch.act, ch.alo, ch.ahi, ch.moves_frame, ch.chain
    frame, offset = ch.frame, ch.offset
    iterations, bias, max_step, still, done = prm.iterations, prm.bias, prm.max_step, prm.still, prm.done
    revolute = tree.revolute
    K, n = Q.shape
    a = act.shape[0]
    T = np.empty((1, n + 1, 4, 4))
    p = np.empty(3)
    J = np.zeros((3, a))
    q = np.empty(n)
    for k in range(K):
        for j in range(n):
            q[j] = Q[k, j]
        for _ in range(iterations):
            _chain_point(T, q, chain, tree, frame, offset, p)
            e0, e1, e2 = aims[k, 0] - p[0], aims[k, 1] - p[1], aims[k, 2] - p[2]
            en2 = e0 * e0 + e1 * e1 + e2 * e2
            for c in range(a):
                j = act[c]
                if not moves_frame[j]:
                    J[0, c] = J[1, c] = J[2, c] = 0.0
                    continue
                z0, z1, z2 = T[0, j + 1, 0, 2], T[0, j + 1, 1, 2], T[0, j + 1, 2, 2]
                if revolute[j]:
                    r0, r1, r2 = p[0] - T[0, j + 1, 0, 3], p[1] - T[0, j + 1, 1, 3], p[2] - T[0, j + 1, 2, 3]
                    J[0, c], J[1, c], J[2, c] = z1 * r2 - z2 * r1, z2 * r0 - z0 * r2, z0 * r1 - z1 * r0
                else:
                    J[0, c], J[1, c], J[2, c] = z0, z1, z2
            lam = 0.5 * en2 + bias
            # M = J J^T + lam I (symmetric positive definite), solved by Cholesky
            m00 = m10 = m11 = m20 = m21 = m22 = 0.0
            for c in range(a):
                j0, j1, j2 = J[0, c], J[1, c], J[2, c]
                m00 += j0 * j0
                m10 += j1 * j0
                m11 += j1 * j1
                m20 += j2 * j0
                m21 += j2 * j1
                m22 += j2 * j2
            m00, m11, m22 = m00 + lam, m11 + lam, m22 + lam
            l00 = math.sqrt(m00)
            l10, l20 = m10 / l00, m20 / l00
            l11 = math.sqrt(m11 - l10 * l10)
            l21 = (m21 - l20 * l10) / l11
            l22 = math.sqrt(m22 - l20 * l20 - l21 * l21)
            y0 = e0 / l00
            y1 = (e1 - l10 * y0) / l11
            y2 = (e2 - l20 * y0 - l21 * y1) / l22
            x2 = y2 / l22
            x1 = (y1 - l21 * x2) / l11
            x0 = (y0 - l10 * x1 - l20 * x2) / l00
            span = 0.0
            for c in range(a):
                span = max(span, abs(J[0, c] * x0 + J[1, c] * x1 + J[2, c] * x2))
            scale = min(1.0, max_step / max(span, 1e-12))
            for c in range(a):
                j = act[c]
                v = q[j] + scale * (J[0, c] * x0 + J[1, c] * x1 + J[2, c] * x2)
                q[j] = min(max(v, lo[c]), hi[c])
            if span <= still or math.sqrt(en2) <= done:
                break
        for j in range(n):
            Q[k, j] = q[j]
        if first:
            _chain_point(T, q, chain, tree, frame, offset, p)
            r0, r1, r2 = p[0] - target[0], p[1] - target[1], p[2] - target[2]
            if math.sqrt(r0 * r0 + r1 * r1 + r2 * r2) <= tol:
                return k
    return K


@njit(cache=True, nogil=True)
def perturbed_in_limits(Q: np.ndarray, per: int, scale: np.ndarray, Z: np.ndarray, act: np.ndarray, tree: TreeArrays,
                        T0: np.ndarray, build: np.ndarray, frame: int, P: np.ndarray,
                        out: np.ndarray) -> int:  # pragma: no cover - compiled
    """The rows of ``np.repeat(Q, per, axis=0)`` with their active joints moved by ``scale * Z``
    that lie within the tree's limits (all joints), written in order into P, with frame
    ``frame`` of each (as :func:`kinematics.model.fk_kernels.frame_over`: the joints ``build``
    built over T0 in one scratch set) into out; returns how many. The same arithmetic, so the
    same bits, as the numpy repeat, ``P[:, act] += scale[:, None] * Z`` and limits test.

    Q (k, n); scale (k * per,); Z (k * per, len(act)); P (k * per, n); out (k * per, 4, 4).
    """
    lo, hi, C, theta, d = tree.lo, tree.hi, tree.const, tree.theta, tree.d
    revolute, parents = tree.revolute, tree.parents
    K, n = Q.shape
    S = np.empty((1, n + 1, 4, 4))
    S[0] = T0
    row = np.empty(n)
    kept = 0
    for r in range(K * per):
        i = r // per
        for j in range(n):
            row[j] = Q[i, j]
        for c in range(act.shape[0]):
            row[act[c]] = row[act[c]] + scale[r] * Z[r, c]
        inside = True
        for j in range(n):
            if not (row[j] >= lo[j] and row[j] <= hi[j]):
                inside = False
                break
        if not inside:
            continue
        for j in range(n):
            P[kept, j] = row[j]
            if build[j]:
                joint_frame(S, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], row[j], revolute[j])
        out[kept] = S[0, frame]
        kept += 1
    return kept
