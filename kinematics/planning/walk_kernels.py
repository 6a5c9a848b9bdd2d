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
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from kinematics.planning.greedy_kernels import _key, key_visited
from kinematics.planning.prefix_kernels import motion_steps, scan_postures
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT

if TYPE_CHECKING:
    from kinematics.model import KinematicTree
    from kinematics.planning.contracts import Checker

WALK_FOUND = 0      # the try WALK_TRY succeeded
WALK_NONE = 1       # every try failed
WALK_FCL = 2        # the screening left WALK_VERDICT for FCL: set WALK_PENDING to its answer, call again

# fields of the ``st`` array (int64): where the loop is, what it counted
WALK_TRY, WALK_PHASE, WALK_I, WALK_J, WALK_PENDING, WALK_VERDICT, WALK_CHECKS, WALK_BEFORE = range(8)
WALK_STATE = 8      # WALK_BEFORE: WALK_CHECKS when the current try began

_FRESH, _POSTURES, _MOTIONS = 0, 1, 2     # WALK_PHASE: a new try, its postures' scan, its motions'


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
    key = np.empty(x.shape[0], dtype=np.int64)
    for c in range(x.shape[0]):
        key[c] = _key(x[c])
    return key_visited(vkeys, n_v, key)


@njit(cache=True, nogil=True)
def walk_tries(U: np.ndarray, q: np.ndarray, act: np.ndarray, alo: np.ndarray, ahi: np.ndarray,
               magnitude: float, dq: float, res: float, lo: np.ndarray, hi: np.ndarray, base: np.ndarray,
               C: np.ndarray, theta: np.ndarray, d: np.ndarray, revolute: np.ndarray, parents: np.ndarray,
               Tbuf: np.ndarray, vkeys: np.ndarray, n_v: int, st: np.ndarray, shape_f: np.ndarray,
               shape_i: np.ndarray, local: np.ndarray, parts: np.ndarray, part_kind: np.ndarray,
               part_f: np.ndarray, prism_v: np.ndarray, mesh_t: np.ndarray, mesh_c: np.ndarray,
               spairs: np.ndarray, free_above: float, hit_below: float, reach: float, exact: bool,
               out: np.ndarray, R_out: np.ndarray, t_out: np.ndarray) -> int:  # pragma: no cover - compiled
    """The tries U[st[WALK_TRY]:] (one direction a row) from where ``st`` says, until one's walk
    is free (motions at resolution ``res``, < 0: postures only) and ends off the trajectory
    (the keys vkeys[:n_v]); returns WALK_FOUND, WALK_NONE or WALK_FCL.

    st[WALK_CHECKS] grows by the checks ``free_motion_prefix`` counts: each posture within
    the limits (lo, hi), then each motion step up to the first posture that is not free.
    """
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
            i, j, v = scan_postures(W, q, k, lo, hi, base, C, theta, d, revolute, parents, Tbuf, False, i, j,
                                    pending, shape_f, shape_i, local, parts, part_kind, part_f, prism_v, mesh_t,
                                    mesh_c, spairs, free_above, hit_below, reach, exact, out, R_out, t_out)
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
            i, j, v = scan_postures(W, q, k, lo, hi, base, C, theta, d, revolute, parents, Tbuf, True, i, j,
                                    pending, shape_f, shape_i, local, parts, part_kind, part_f, prism_v, mesh_t,
                                    mesh_c, spairs, free_above, hit_below, reach, exact, out, R_out, t_out)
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


def first_free_walk(U: np.ndarray, q: np.ndarray, act: np.ndarray, magnitude: float, dq: float, res: float,
                    lo: np.ndarray, hi: np.ndarray, tree: KinematicTree, Tbuf: np.ndarray, vkeys: np.ndarray,
                    inputs: tuple, checker: Checker) -> tuple[int, int, int]:
    """:func:`walk_tries` to the end, the checker's FCL answering what the screening leaves:
    (the first successful try or -1, the checks counted, those of the successful try). ``Tbuf``: (1, n+1, 4, 4) scratch;
    ``inputs``: the checker's ``screen_inputs()``; ``vkeys``: the trajectory's posture keys."""
    st = new_walk_state()
    while True:
        code = walk_tries(U, q, act, lo[act], hi[act], magnitude, dq, res, lo, hi, tree.base, tree._const,
                          tree._theta, tree._d, tree._revolute, tree.parents, Tbuf, vkeys, len(vkeys), st, *inputs)
        if code != WALK_FCL:
            if code != WALK_FOUND:
                return -1, int(st[WALK_CHECKS]), 0
            return int(st[WALK_TRY]), int(st[WALK_CHECKS]), int(st[WALK_CHECKS] - st[WALK_BEFORE])
        if st[WALK_VERDICT] == NON_FINITE:
            checker.check(Tbuf)                   # raises the checker's InputError
        st[WALK_PENDING] = int(checker.fcl_rows_collide(int(st[WALK_VERDICT])))
