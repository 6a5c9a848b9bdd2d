"""The posture perturbation agent's random walks, tried in one compiled loop.

:func:`walk_tries` takes the agent's tries one after the other, each as
:class:`kinematics.planning.posture.PosturePerturbation` takes it in Python: the direction
normalised, the goal clipped to the joint limits, the walk to it in steps of at most dq
(:func:`kinematics.planning.motion.interpolate`), its free prefix as
:meth:`kinematics.planning.soo._Search.free_motion_prefix` finds it with the checker's compiled
screening (:func:`scan_postures` on the postures, then on the motions between them), and
whether its end is on the trajectory. It stops at the first try that succeeds, or comes back
for the checker's FCL when the screening cannot decide a posture (the planner answers and calls
again: the scan goes on where it stopped). Element-wise IEEE arithmetic in the order numpy
does it, so the walks, verdicts and counts of checks are bitwise those of the Python loop.

numba reads module globals as compile-time constants, so the codes below are free in the kernel.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import NO, YES, TreeArrays
from kinematics.planning.greedy_kernels import int_key, key_visited
from kinematics.planning.prefix_kernels import motion_steps, scan_postures
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT, SceneArrays

if TYPE_CHECKING:
    from kinematics.planning.contracts import ScreeningChecker

WALK_FOUND = 0      # the try WALK_TRY succeeded
WALK_NONE = 1       # every try failed
WALK_FCL = 2        # the screening left WALK_VERDICT for FCL: set WALK_PENDING to its answer, call again

# fields of the ``st`` array (int64): where the loop is, what it counted
WALK_TRY, WALK_PHASE, WALK_I, WALK_J, WALK_PENDING, WALK_VERDICT, WALK_CHECKS, WALK_BEFORE = range(8)
WALK_STATE = 8      # WALK_BEFORE: WALK_CHECKS when the current try began

_FRESH, _POSTURES, _MOTIONS = 0, 1, 2     # WALK_PHASE: a new try, its postures' scan, its motions'


class WalkTries(NamedTuple):
    """What a posture perturbation's walks are: act (m,) int64 the active joints, alo, ahi (m,)
    their limits, magnitude the walk's length (infinity norm), dq its step, res the motion
    resolution (< 0: postures only)."""

    act: np.ndarray
    alo: np.ndarray
    ahi: np.ndarray
    magnitude: float
    dq: float
    res: float


def new_walk_state() -> np.ndarray:
    """The ``st`` array of a first :func:`walk_tries` call."""
    st = np.zeros(WALK_STATE, dtype=np.int64)
    st[WALK_PENDING] = -1
    return st


@njit(cache=True, nogil=True)
def walk(u: np.ndarray, q: np.ndarray, act: np.ndarray, alo: np.ndarray, ahi: np.ndarray, magnitude: float,
         dq: float) -> np.ndarray:  # pragma: no cover - compiled
    """The walk of one try, (k, n): u (m,) the drawn direction of the active joints ``act``
    (limits alo, ahi). numpy's arithmetic: u / max(max |u|, 1e-12), the goal
    clip(q + magnitude u), then q + s (goal - q), s = i / k."""
    m, n = act.shape[0], q.shape[0]
    big = 0.0
    for c in range(m):
        big = max(big, abs(u[c]))
    big = max(big, 1e-12)
    goal = q.copy()
    for c in range(m):
        x = q[act[c]] + magnitude * (u[c] / big)
        if x < alo[c]:
            x = alo[c]
        if x > ahi[c]:
            x = ahi[c]
        goal[act[c]] = x
    span = 0.0
    for c in range(n):
        span = max(span, abs(goal[c] - q[c]))
    k = max(1, math.ceil(span / dq - 1e-9))
    W = np.empty((k, n))
    for i in range(k):
        s = (i + 1) / k
        for c in range(n):
            W[i, c] = q[c] + s * (goal[c] - q[c])
    return W


@njit(cache=True, nogil=True)
def _on_trajectory(x: np.ndarray, vkeys: np.ndarray, n_v: int) -> bool:  # pragma: no cover - compiled
    """Whether posture x's key (``posture_key``: round(x * 1e9) half to even) is in vkeys[:n_v]."""
    return key_visited(vkeys, n_v, int_key(x))


@njit(cache=True, nogil=True)
def walk_tries(U: np.ndarray, q: np.ndarray, wt: WalkTries, tree: TreeArrays, Tbuf: np.ndarray, vkeys: np.ndarray,
               st: np.ndarray, sc: SceneArrays) -> int:  # pragma: no cover - compiled
    """The tries U[st[WALK_TRY]:] (one direction a row) from where ``st`` says, until one's walk
    is free (motions at resolution ``wt.res``, < 0: postures only) and ends off the trajectory
    (the keys vkeys, (V, n) int64); returns WALK_FOUND, WALK_NONE or WALK_FCL.

    st[WALK_CHECKS] grows by the checks ``free_motion_prefix`` counts: each posture within
    the tree's limits, then each motion step up to the first posture that is not free.
    """
    act, alo, ahi, magnitude, dq, res = wt.act, wt.alo, wt.ahi, wt.magnitude, wt.dq, wt.res
    lo, hi, n_v = tree.lo, tree.hi, vkeys.shape[0]
    t = st[WALK_TRY]
    while t < U.shape[0]:
        W = walk(U[t], q, act, alo, ahi, magnitude, dq)
        N = W.shape[0]
        phase, i, j, pending = st[WALK_PHASE], st[WALK_I], st[WALK_J], st[WALK_PENDING]
        if phase == _FRESH:
            st[WALK_BEFORE] = st[WALK_CHECKS]
            for r in range(N):
                inside = True
                for c in range(W.shape[1]):
                    if not (W[r, c] >= lo[c] and W[r, c] <= hi[c]):
                        inside = False
                        break
                if inside:
                    st[WALK_CHECKS] += 1
            phase, i, j, pending = _POSTURES, 0, 0, -1
        k = np.ones(N, dtype=np.int64)
        if phase == _POSTURES:
            i, j, v = scan_postures(W, q, k, tree, Tbuf, NO, i, j, pending, sc)
            if v != 0 and v != PROVEN_HIT:
                st[WALK_TRY], st[WALK_PHASE], st[WALK_I], st[WALK_J], st[WALK_VERDICT] = t, phase, i, j, v
                return WALK_FCL
            if res >= 0.0 and i > 0:
                k = motion_steps(W[:i], q, res)
                more = 0
                for r in range(i):
                    st[WALK_CHECKS] += k[r] - 1
                    more = max(more, k[r])
                # only a walk free to its end can succeed: the motions of a shorter prefix are
                # counted, never looked at (their verdict would not change the answer)
                if more > 1 and i == N:
                    phase, i, j, pending = _MOTIONS, 0, 0, -1
        elif res >= 0.0:
            k = motion_steps(W, q, res)
        if phase == _MOTIONS:
            i, j, v = scan_postures(W, q, k, tree, Tbuf, YES, i, j, pending, sc)
            if v != 0 and v != PROVEN_HIT:
                st[WALK_TRY], st[WALK_PHASE], st[WALK_I], st[WALK_J], st[WALK_VERDICT] = t, phase, i, j, v
                return WALK_FCL
        st[WALK_PHASE], st[WALK_I], st[WALK_J], st[WALK_PENDING] = _FRESH, 0, 0, -1
        if i == N and not _on_trajectory(W[N - 1], vkeys, n_v):
            st[WALK_TRY] = t
            return WALK_FOUND
        t += 1
    st[WALK_TRY] = t
    return WALK_NONE


def first_free_walk(U: np.ndarray, q: np.ndarray, wt: WalkTries, tree: TreeArrays, Tbuf: np.ndarray,
                    vkeys: np.ndarray, checker: ScreeningChecker) -> tuple[int, int, int]:
    """:func:`walk_tries` to the end, the checker's FCL answering what the screening leaves:
    (the first successful try or -1, the checks counted, those of the successful try).
    ``Tbuf``: (1, n+1, 4, 4) scratch; ``vkeys``: the trajectory's posture keys."""
    st = new_walk_state()
    sc = checker.screen_arrays
    while True:
        code = walk_tries(U, q, wt, tree, Tbuf, vkeys, st, sc)
        if code != WALK_FCL:
            if code != WALK_FOUND:
                return -1, int(st[WALK_CHECKS]), 0
            return int(st[WALK_TRY]), int(st[WALK_CHECKS]), int(st[WALK_CHECKS] - st[WALK_BEFORE])
        if st[WALK_VERDICT] == NON_FINITE:
            checker.check(Tbuf)                   # raises the checker's InputError
        st[WALK_PENDING] = int(checker.fcl_rows_collide(int(st[WALK_VERDICT])))
