"""The greedy descent compiled: runs of greedy steps (paper Fig. 1) in one call.

:func:`greedy_run` takes greedy steps one after the other, the greedy step written once: the
candidates' D, their order (stable, NaNs last), the tabu set, each candidate built and screened
in order with the checker's compiled screening, the motion to the first free one screened at
the motion resolution, the trajectory's visited postures. It stops at a local minimum, at a
step the screening cannot decide (the planner's FCL then finishes that step in Python, with the
same kernels: :meth:`kinematics.planning.soo._Search.handover`), or when the planner must look
(the target reached, the step budget, a new best distance while interventions wait to learn
whether they helped, a full batch). The cos and sin of the joints that a candidate does not turn
are kept from the posture instead of recomputed (as ``math.cos`` gives them). Its plain
reference is ``tests/kinematics/plain_reference.greedy_step``.

numba reads module globals as compile-time constants, so the codes below are free in the kernel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import ZERO, TreeArrays
from kinematics.planning.kernels import (
    CandidateBuffers,
    ObjectiveArrays,
    copy_frame,
    joint_term,
    joint_terms,
    kept_candidate_distances,
    moved_frame,
)
from kinematics.scene.collision_kernels import PROVEN_HIT, SHAPE_CAPSULE, SceneArrays, screen_moved

RUN_MINIMUM = 0     # the next step is a local minimum: no free candidate, or it is visited
RUN_STOPPED = 1     # steps made; the planner looks before the next one
RUN_HANDOVER = 2    # the next step needs FCL: RUN_COUNT, RUN_AT, RUN_POS and RUN_VERDICT say where

# fields of the run's ``info`` array
RUN_STEPS, RUN_CHECKS, RUN_COUNT, RUN_AT, RUN_POS, RUN_VERDICT, RUN_VISITED = range(7)
RUN_INFO = 7


class SearchState(NamedTuple):
    """The arrays of one plan's greedy search, owned by the planner's search state
    (``soo._Search``), built once per plan (``vkeys`` and ``tabu`` replaced as they grow).

    cand : CandidateBuffers, the scratch of a step's candidates
    cs (n, 3) q's joint terms; qkey (n,) int64 q's posture key; smoved (n, S) bool the body
    shapes each joint moves (:func:`shapes_moved`); Tout, Tm (1, n+1, 4, 4) a candidate's and
    a motion posture's frames; tabu (k, n) int64 the tabu keys; vkeys (V, n) int64 the visited
    keys in order; Qout (B, n), Dout (B,) a run's steps and their D; info (RUN_INFO,) int64.
    """

    cand: CandidateBuffers
    cs: np.ndarray
    qkey: np.ndarray
    smoved: np.ndarray
    Tout: np.ndarray
    Tm: np.ndarray
    tabu: np.ndarray
    vkeys: np.ndarray
    Qout: np.ndarray
    Dout: np.ndarray
    info: np.ndarray


class RunLimits(NamedTuple):
    """Where a greedy run stands and when it stops: n_v the visited keys so far; res the motion
    resolution (<= 0: postures only); eps the goal distance; best the plan's best D;
    stop_on_best: stop after a step below best; steps_left the greedy steps the budget allows."""

    n_v: int
    res: float
    eps: float
    best: float
    stop_on_best: bool
    steps_left: int


def shapes_moved(moves: np.ndarray, shape_i: np.ndarray) -> np.ndarray:
    """(n, S) bool: whether joint a moves body shape s (its frame, ``shape_i[s, 0]``, is one
    the joint carries; frame 0, the base, never moves). ``moves``: ``TreeArrays.moves``."""
    frame = shape_i[:, 0]
    out = np.zeros((moves.shape[0], len(frame)), dtype=bool)
    on = frame > 0
    out[:, on] = moves[:, frame[on] - 1]
    return out


@njit(cache=True, nogil=True, inline="always")
def _after(a: float, x: float) -> bool:  # pragma: no cover - compiled
    """Whether D a sorts after x: larger, or NaN after any number (numpy's order of NaNs)."""
    return a > x or (math.isnan(a) and not math.isnan(x))


@njit(cache=True, nogil=True)
def _sorted_candidates(T0, q, cs, joints, deltas, tree, ob, buf, ca, e):  # pragma: no cover - compiled
    """The D of the candidates within the limits (:func:`kept_candidate_distances`, no
    allocation: ``e`` (n_terms,) scratch) and the kept ones in order of D into ``buf.order``,
    ``buf.D_sorted``: a stable insertion sort (equal D keep their order, NaNs last); returns
    their count."""
    count = kept_candidate_distances(T0, q, cs, joints, deltas, tree, ob, buf, ca, e)
    D, keep, order, D_sorted = buf.D, buf.keep, buf.order, buf.D_sorted
    for i in range(count):
        x, k = D[i], keep[i]
        m = i
        while m > 0 and _after(D_sorted[m - 1], x):     # strictly after: equal D keep their order
            D_sorted[m], order[m] = D_sorted[m - 1], order[m - 1]
            m -= 1
        D_sorted[m], order[m] = x, k
    return count


@njit(cache=True, nogil=True)
def _build(T0, q, cs, a, delta, tree, Tout, ca):  # pragma: no cover - compiled
    """The frames of q with joint a moved by delta into Tout[0] (those a carries rebuilt),
    given Tout[0] holds q's frames T0 (:func:`_restore` puts them back)."""
    moves = tree.moves
    joint_term(q[a] + delta, tree.theta[a], tree.d[a], tree.revolute[a], ca)
    for j in range(a, q.shape[0]):
        if moves[a, j]:
            moved_frame(Tout, 0, j, a, tree.parents, tree.const, cs, ca)


@njit(cache=True, nogil=True)
def _restore(T0, a, moves, Tout):  # pragma: no cover - compiled
    """Tout[0] back to the frames T0 after :func:`_build` moved joint a."""
    for j in range(a, moves.shape[0]):
        if moves[a, j]:
            copy_frame(Tout, 0, T0, j + 1)


@njit(cache=True, nogil=True, inline="always")
def key_of(x: float) -> int:  # pragma: no cover - compiled
    """A joint value's part of a posture's key: round(x * 1e9) half to even, as numpy rounds."""
    return np.int64(np.rint(x * 1e9))


@njit(cache=True, nogil=True)
def int_key(q: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """A posture's identity on the trajectory, (n,) int64: q rounded to 1e-9 rad (so that
    q + dq - dq == q), the rows of the planner's visited and tabu keys. The one home of the
    posture key (``contracts.posture_key`` is its bytes)."""
    out = np.empty(q.shape[0], dtype=np.int64)
    for j in range(q.shape[0]):
        out[j] = key_of(q[j])
    return out


@njit(cache=True, nogil=True)
def _visited(vkeys, n_v, qkey, a, key_a) -> bool:  # pragma: no cover - compiled
    """Whether q's key with joint a's replaced by key_a is among vkeys[:n_v]."""
    n = qkey.shape[0]
    for r in range(n_v):
        if vkeys[r, a] != key_a:
            continue
        same = True
        for j in range(n):
            if j != a and vkeys[r, j] != qkey[j]:
                same = False
                break
        if same:
            return True
    return False


@njit(cache=True, nogil=True)
def key_visited(vkeys: np.ndarray, n_v: int, key: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether the key (n,) is among vkeys[:n_v]."""
    return _visited(vkeys, n_v, key, ZERO, key[0])


@njit(cache=True, nogil=True)
def drop_tabu(tabu: np.ndarray, q: np.ndarray, qkey: np.ndarray, joints: np.ndarray, deltas: np.ndarray,
              order: np.ndarray, D: np.ndarray, count: int) -> int:  # pragma: no cover - compiled
    """Keep, in place and in order, the candidates ``order[:count]`` (their D in ``D``) whose
    posture's key (q's key ``qkey`` with the moved joint's replaced) is not among the tabu keys
    (k, n); returns how many are kept."""
    kept = 0
    for i in range(count):
        a = joints[order[i]]
        if not _visited(tabu, tabu.shape[0], qkey, a, key_of(q[a] + deltas[order[i]])):
            order[kept], D[kept] = order[i], D[i]
            kept += 1
    return kept


@njit(cache=True, nogil=True, inline="always")
def _apart(lo, hi, s, blo, bhi, reach) -> bool:  # pragma: no cover - compiled
    """Whether box s of (lo, hi) and the box (blo, bhi) are apart by more than reach on an axis."""
    for i in range(3):
        if lo[s, i] - reach > bhi[i] or blo[i] > hi[s, i] + reach:
            return True
    return False


@njit(cache=True, nogil=True)
def _motion_far(T, Tc, moved, a, delta, revolute, sc, lo, hi) -> bool:  # pragma: no cover - compiled
    """Whether every posture on the way of joint a's move by delta, from frames T (n+1, 4, 4) to
    Tc (1, n+1, 4, 4), has each moved body shape's box farther than ``reach`` from every
    obstacle part's and every other shape's box, so that ``screen_moved`` finds it free.

    The shapes a joint carries turn rigidly about its axis (through the origin of frame a + 1),
    so each capsule end point moves on an arc of radius rho (at most its distance to that
    origin) through |delta|, which stays within rho (1 - cos(|delta| / 2)), the sagitta, of the
    chord between its two ends (a prismatic joint: along the chord). The box of the two
    postures' ends padded by the radius and the sagitta (and 1e-9 m for rounding) therefore
    holds the shape on the whole way. Only capsules are bounded; a moved box shape says no.
    """
    shape_f, shape_i, parts, spairs, reach = sc.shape_f, sc.shape_i, sc.parts, sc.spairs, sc.reach
    S, M = shape_f.shape[0], parts.shape[0]
    sag = 1.0 - math.cos(0.5 * abs(delta)) if revolute else 0.0
    ox, oy, oz = T[a + 1, 0, 3], T[a + 1, 1, 3], T[a + 1, 2, 3]
    for s in range(S):
        F, G = T[shape_i[s, 0]], Tc[0, shape_i[s, 0]]
        if not moved[s]:
            if spairs.shape[0]:                  # its box, for the self-collision pairs
                r = shape_f[s, 6]
                for i in range(3):
                    u = F[i, 0] * shape_f[s, 0] + F[i, 1] * shape_f[s, 1] + F[i, 2] * shape_f[s, 2] + F[i, 3]
                    v = F[i, 0] * shape_f[s, 3] + F[i, 1] * shape_f[s, 4] + F[i, 2] * shape_f[s, 5] + F[i, 3]
                    if shape_i[s, 1] == SHAPE_CAPSULE:
                        lo[s, i], hi[s, i] = min(u, v) - r, max(u, v) + r
                    else:                        # a box: centre +- |R| half extents
                        e = (abs(F[i, 0]) * shape_f[s, 3] + abs(F[i, 1]) * shape_f[s, 4]
                             + abs(F[i, 2]) * shape_f[s, 5])
                        lo[s, i], hi[s, i] = u - e, u + e
            continue
        if shape_i[s, 1] != SHAPE_CAPSULE:
            return False
        rho2 = 0.0
        for e in range(2):
            x, y, z = shape_f[s, 3 * e], shape_f[s, 3 * e + 1], shape_f[s, 3 * e + 2]
            px = F[0, 0] * x + F[0, 1] * y + F[0, 2] * z + F[0, 3] - ox
            py = F[1, 0] * x + F[1, 1] * y + F[1, 2] * z + F[1, 3] - oy
            pz = F[2, 0] * x + F[2, 1] * y + F[2, 2] * z + F[2, 3] - oz
            rho2 = max(rho2, px * px + py * py + pz * pz)
        pad = shape_f[s, 6] + math.sqrt(rho2) * sag + 1e-9
        for i in range(3):
            b0, b1 = F[i, 0] * shape_f[s, 0] + F[i, 1] * shape_f[s, 1] + F[i, 2] * shape_f[s, 2] + F[i, 3], 0.0
            b1 = F[i, 0] * shape_f[s, 3] + F[i, 1] * shape_f[s, 4] + F[i, 2] * shape_f[s, 5] + F[i, 3]
            c0 = G[i, 0] * shape_f[s, 0] + G[i, 1] * shape_f[s, 1] + G[i, 2] * shape_f[s, 2] + G[i, 3]
            c1 = G[i, 0] * shape_f[s, 3] + G[i, 1] * shape_f[s, 4] + G[i, 2] * shape_f[s, 5] + G[i, 3]
            lo[s, i] = min(min(b0, b1), min(c0, c1)) - pad
            hi[s, i] = max(max(b0, b1), max(c0, c1)) + pad
        for o in range(M):
            if not _apart(lo, hi, s, parts[o, 0], parts[o, 1], reach):
                return False
    for p in range(spairs.shape[0]):
        i, j = spairs[p, 0], spairs[p, 1]
        if (moved[i] or moved[j]) and not _apart(lo, hi, i, lo[j], hi[j], reach):
            return False
    return True


@njit(cache=True, nogil=True)
def greedy_run(T: np.ndarray, q: np.ndarray, joints: np.ndarray, deltas: np.ndarray, tree: TreeArrays,
               ob: ObjectiveArrays, sc: SceneArrays, ss: SearchState, lim: RunLimits) -> int:  # pragma: no cover
    """Greedy steps from q (frames T, updated in place) until the planner must look; returns a
    RUN_ code. ``ss.cs`` and ``ss.qkey``: q's joint terms and key, set here and kept along the
    steps.

    Each step made is written to ss.Qout / ss.Dout (row = step) and its key to
    ss.vkeys[n_v + step] (Qout's length bounds the run); ``ss.info`` gets the steps made, the
    checks they counted, and with RUN_HANDOVER the next step's candidate count, the position its
    screening segment started at, the candidate the screening stopped at and its verdict (the
    checks of that segment not counted: the hand-over counts them). ``lim``:
    see :class:`RunLimits`. A candidate is screened only for the pairs with a shape it moved
    (``screen_moved``): q is collision-free, so the others are, bitwise as they are in q.
    """
    cs, qkey, smoved, Tout, Tm, tabu, vkeys = ss.cs, ss.qkey, ss.smoved, ss.Tout, ss.Tm, ss.tabu, ss.vkeys
    Qout, Dout, info, order, D_sorted = ss.Qout, ss.Dout, ss.info, ss.cand.order, ss.cand.D_sorted
    n_v, res, eps, best = lim.n_v, lim.res, lim.eps, lim.best
    stop_on_best, steps_left = lim.stop_on_best, lim.steps_left
    ca, e = np.empty(3), np.empty(ob.kind.shape[0])
    lo_b, hi_b = np.empty((sc.shape_f.shape[0], 3)), np.empty((sc.shape_f.shape[0], 3))
    checks, steps = 0, 0
    code = RUN_STOPPED
    info[RUN_VISITED] = 0
    joint_terms(q, tree, cs)
    for j in range(q.shape[0]):
        qkey[j] = key_of(q[j])
    Tout[0] = T                                   # _build's starting frames, kept by _restore
    while steps < Qout.shape[0] and steps < steps_left:
        count = _sorted_candidates(T, q, cs, joints, deltas, tree, ob, ss.cand, ca, e)
        if tabu.shape[0]:
            count = drop_tabu(tabu, q, qkey, joints, deltas, order, D_sorted, count)
        if count == 0:
            code = RUN_MINIMUM
            break
        chosen, at, handover = -1, 0, False
        while at < count:
            pos = at
            v = PROVEN_HIT
            while pos < count:                     # screen_in_order, with the kept joint terms
                k = order[pos]
                _build(T, q, cs, joints[k], deltas[k], tree, Tout, ca)
                v = screen_moved(Tout, 0, smoved[joints[k]], sc)
                if v != PROVEN_HIT:
                    break
                _restore(T, joints[k], tree.moves, Tout)
                pos += 1
            if pos == count:
                checks += count - at
                break
            if v != 0:                             # FCL rows, or a non-finite posture
                handover = True
                break
            k = order[pos]
            a, delta = joints[k], deltas[k]
            if res > 0.0 and abs(delta) > res:    # the motion, at the motion resolution
                kk = math.ceil(abs(delta) / res - 1e-9)
                blocked = False
                far = _motion_far(T, Tout, smoved[a], a, delta, tree.revolute[a], sc, lo_b, hi_b)
                if not far:
                    Tm[0] = T                     # each posture on the way rebuilds the same frames
                for i in range(1, 1 if far else kk):      # far: each screens free on its boxes
                    _build(T, q, cs, a, delta * i / kk, tree, Tm, ca)
                    mv = screen_moved(Tm, 0, smoved[a], sc)
                    if mv == PROVEN_HIT:
                        blocked = True
                        break
                    if mv != 0:
                        handover = True
                        break
                if handover:
                    break
                checks += pos + 1 - at + kk - 1
                if blocked:
                    _restore(T, a, tree.moves, Tout)
                    at = pos + 1
                    continue
            else:
                checks += pos + 1 - at
            chosen = pos
            break
        if handover:
            info[RUN_COUNT], info[RUN_AT], info[RUN_POS], info[RUN_VERDICT] = count, at, pos, v
            code = RUN_HANDOVER
            break
        if chosen < 0:
            code = RUN_MINIMUM
            break
        k = order[chosen]
        a = joints[k]
        qa = q[a] + deltas[k]
        key_a = key_of(qa)
        if _visited(vkeys, n_v + steps, qkey, a, key_a):
            info[RUN_VISITED] = 1
            code = RUN_MINIMUM
            break
        q[a] = qa
        qkey[a] = key_a
        joint_term(qa, tree.theta[a], tree.d[a], tree.revolute[a], cs[a])
        T[:] = Tout[0]
        Dk = D_sorted[chosen]
        Qout[steps] = q
        Dout[steps] = Dk
        vkeys[n_v + steps] = qkey
        steps += 1
        if Dk < best:
            best = Dk
            if stop_on_best:
                break
        if Dk <= eps:
            break
    info[RUN_STEPS], info[RUN_CHECKS] = steps, checks
    return code
