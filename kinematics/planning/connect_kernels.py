"""Compiled (numba) runs of the RRT-Connect agent (:mod:`kinematics.planning.connect`).

:func:`connect_run` grows the two trees, extension after extension, in one call: nearest
neighbour, steering, the segment's postures, their FK and their collision screening
(:func:`kinematics.scene.collision_kernels.screen`). It stops when the trees join, when the
budget is spent, when the samples given run out, when a tree's arrays are full, and when a
posture needs FCL (the screening could not decide it): the caller asks the checker's FCL, puts
the answer in ``st[PENDING]`` and calls again; the run goes on where it stopped. The choices are
those of the plain loop (``ConnectEscape``'s Python search) with the same samples, bitwise: the
same interpolation, the same steering, the same squared distances (summed in numpy's pairwise
order, so ties and rounding fall the same way) and the same FK routine.

numba reads module globals as compile-time constants, so the codes below are free in the kernel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from kinematics.model.fk_kernels import NO, YES, ZERO, TreeArrays, frame_of, joint_frame
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT, SceneArrays, screen

FIRST_CHUNK = 8      # postures of a segment checked in the first batched call; each next call doubles
# numpy's pairwise summation adds blocks of this many elements with 8 partial sums
PAIRWISE_BLOCK = 128

# Fields of the run's state vector ``st`` (int64).
(IT, PHASE, STAGE, A_IS_GOAL, NEAR, K, POS, NEW, WORK, CHECKS, PENDING, FREE, N_START, N_GOAL, JOIN_START,
 JOIN_GOAL, VERDICT) = range(17)
N_FIELDS = 17
# Phases: between extensions, extending tree a toward a sample, connecting tree b to a's new node.
IDLE, EXTEND, CONNECT = 0, 1, 2
# Stages of a segment: checking its postures, then adding its nodes.
SCAN, ADD = 0, 1
# How a search rebuilds joint j's frame (``moved[j]``): not at all (the active joints do not move
# it), from the joint's value (an active joint), or from its kept cos, sin and offset (a joint
# that is not active below an active one: its own transform stays, its frame moves).
STILL, ACTIVE, CARRIED = 0, 1, 2
# What connect_run returns.
RUN_JOINED, RUN_BUDGET, RUN_SAMPLES, RUN_FCL, RUN_NON_FINITE, RUN_FULL = 0, 1, 2, 3, 4, 5


class SegmentArrays(NamedTuple):
    """How one search builds its postures: q (n,) the posture (its active joints overwritten),
    act (m,) int64 the active joints, Tbuf (1, n+1, 4, 4) q's frames (those the active joints
    move rebuilt), moved (n,) int64 and kept (n, 3): see :func:`moved_frames`."""

    q: np.ndarray
    act: np.ndarray
    Tbuf: np.ndarray
    moved: np.ndarray
    kept: np.ndarray


class ConnectTrees(NamedTuple):
    """The two trees' nodes (active joints) and parents (-1 at a root), as arrays with room."""

    start_q: np.ndarray
    start_parent: np.ndarray
    goal_q: np.ndarray
    goal_parent: np.ndarray


class ConnectWork(NamedTuple):
    """A run's scratch: x (m,) the sample, seg_a, seg_b (m,) the segment, order its check order."""

    x: np.ndarray
    seg_a: np.ndarray
    seg_b: np.ndarray
    order: np.ndarray


class ConnectLimits(NamedTuple):
    """step the longest edge, res the postures' spacing on a segment, every the postures per
    node added, budget the work (nodes) allowed."""

    step: float
    res: float
    every: int
    budget: int


def new_state(n_start: int, n_goal: int) -> np.ndarray:
    """A run's state vector: nothing drawn, tree a the start tree, no pending FCL answer."""
    st = np.zeros(N_FIELDS, dtype=np.int64)
    st[PENDING], st[N_START], st[N_GOAL] = -1, n_start, n_goal
    st[JOIN_START] = st[JOIN_GOAL] = -1
    return st


@njit(cache=True, nogil=True, inline="always")
def _sq(Q: np.ndarray, i: int, x: np.ndarray, j: int) -> float:  # pragma: no cover - compiled
    t = Q[i, j] - x[j]
    return t * t


@njit(cache=True, nogil=True)
def _block(Q: np.ndarray, i: int, x: np.ndarray, start: int, n: int) -> float:  # pragma: no cover
    """sum_j (Q[i, j] - x[j])**2 over j in [start, start + n), n <= PAIRWISE_BLOCK, as numpy's
    pairwise sum adds a block: in order below 8, else in 8 partial sums."""
    if n < 8:
        s = 0.0
        for j in range(start, start + n):
            t = Q[i, j] - x[j]
            s += t * t
        return s
    r0 = _sq(Q, i, x, start)
    r1 = _sq(Q, i, x, start + 1)
    r2 = _sq(Q, i, x, start + 2)
    r3 = _sq(Q, i, x, start + 3)
    r4 = _sq(Q, i, x, start + 4)
    r5 = _sq(Q, i, x, start + 5)
    r6 = _sq(Q, i, x, start + 6)
    r7 = _sq(Q, i, x, start + 7)
    j = 8
    while j < n - n % 8:
        b = start + j
        r0 += _sq(Q, i, x, b)
        r1 += _sq(Q, i, x, b + 1)
        r2 += _sq(Q, i, x, b + 2)
        r3 += _sq(Q, i, x, b + 3)
        r4 += _sq(Q, i, x, b + 4)
        r5 += _sq(Q, i, x, b + 5)
        r6 += _sq(Q, i, x, b + 6)
        r7 += _sq(Q, i, x, b + 7)
        j += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while j < n:
        t = Q[i, start + j] - x[start + j]
        s += t * t
        j += 1
    return s


@njit(cache=True, nogil=True, inline="always")
def _half(n: int) -> int:  # pragma: no cover - compiled
    h = n // 2
    return h - h % 8


# numpy halves a longer run at a multiple of 8 and adds the halves; written out to three levels
# (up to about 1000 joints) because numba does not cache recursive functions safely.
@njit(cache=True, nogil=True)
def _split1(Q: np.ndarray, i: int, x: np.ndarray, start: int, n: int) -> float:  # pragma: no cover
    if n <= PAIRWISE_BLOCK:
        return _block(Q, i, x, start, n)
    h = _half(n)
    return _block(Q, i, x, start, h) + _block(Q, i, x, start + h, n - h)


@njit(cache=True, nogil=True)
def _split2(Q: np.ndarray, i: int, x: np.ndarray, start: int, n: int) -> float:  # pragma: no cover
    if n <= PAIRWISE_BLOCK:
        return _block(Q, i, x, start, n)
    h = _half(n)
    return _split1(Q, i, x, start, h) + _split1(Q, i, x, start + h, n - h)


@njit(cache=True, nogil=True)
def _pairwise(Q: np.ndarray, i: int, x: np.ndarray) -> float:  # pragma: no cover - compiled
    """sum_j (Q[i, j] - x[j])**2, as numpy's pairwise sum adds it."""
    n = x.shape[0]
    if n <= PAIRWISE_BLOCK:
        return _block(Q, i, x, ZERO, n)
    h = _half(n)
    return _split2(Q, i, x, ZERO, h) + _split2(Q, i, x, h, n - h)


@njit(cache=True, nogil=True)
def nearest(Q: np.ndarray, n: int, x: np.ndarray) -> int:  # pragma: no cover - compiled
    """``argmin(((Q[:n] - x) ** 2).sum(axis=1))``, bitwise as numpy computes it (the first of
    equal nodes). The common sizes are written out in the loop over the nodes: a call per node
    would cost more than the sum; a node whose first 8 terms already add up to the best so far
    is skipped (exact: see the comment there)."""
    m = x.shape[0]
    best, at = math.inf, 0
    if m < 8:
        for i in range(n):
            s = 0.0
            for j in range(m):
                s += _sq(Q, i, x, j)
            if s < best:
                best, at = s, i
    elif m <= PAIRWISE_BLOCK:
        top = m - m % 8
        for i in range(n):
            r0, r1, r2, r3 = _sq(Q, i, x, 0), _sq(Q, i, x, 1), _sq(Q, i, x, 2), _sq(Q, i, x, 3)
            r4, r5, r6, r7 = _sq(Q, i, x, 4), _sq(Q, i, x, 5), _sq(Q, i, x, 6), _sq(Q, i, x, 7)
            # Rounded sums of non-negative terms never fall as terms are added, so the sum of
            # the first 8 is a lower bound of the node's: past the best, it cannot win.
            if m > 8 and ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)) >= best:
                continue
            j = 8
            while j < top:
                r0 += _sq(Q, i, x, j)
                r1 += _sq(Q, i, x, j + 1)
                r2 += _sq(Q, i, x, j + 2)
                r3 += _sq(Q, i, x, j + 3)
                r4 += _sq(Q, i, x, j + 4)
                r5 += _sq(Q, i, x, j + 5)
                r6 += _sq(Q, i, x, j + 6)
                r7 += _sq(Q, i, x, j + 7)
                j += 8
            s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
            while j < m:
                s += _sq(Q, i, x, j)
                j += 1
            if s < best:
                best, at = s, i
    else:
        for i in range(n):
            s = _pairwise(Q, i, x)
            if s < best:
                best, at = s, i
    return at


@njit(cache=True, nogil=True)
def n_postures(a: np.ndarray, b: np.ndarray, res: float) -> int:  # pragma: no cover - compiled
    """How many postures :func:`kinematics.planning.motion.interpolate` puts on segment a-b."""
    span = 0.0
    for j in range(a.shape[0]):
        span = max(span, abs(b[j] - a[j]))
    return max(1, math.ceil(span / res - 1e-9))


@njit(cache=True, nogil=True)
def _posture(a: np.ndarray, b: np.ndarray, i: int, k: int, q: np.ndarray, act: np.ndarray) -> None:  # pragma: no cover
    """Posture i of the k on segment a-b (as ``interpolate``) into the active joints of q."""
    s = (i + 1) / k
    for j in range(act.shape[0]):
        q[act[j]] = a[j] + s * (b[j] - a[j])


@njit(cache=True, nogil=True)
def _inside(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:  # pragma: no cover - compiled
    for j in range(q.shape[0]):
        if not (q[j] >= lo[j] and q[j] <= hi[j]):
            return False
    return True


def moved_frames(tree: TreeArrays, act: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How a search moving the joints ``act`` from q rebuilds each frame: (n,) int64 STILL,
    ACTIVE or CARRIED, and (n, 3) the cos, sin and offset of the CARRIED joints (computed as
    the FK computes them)."""
    moved = np.where(tree.moves[act].any(axis=0), CARRIED, STILL).astype(np.int64)
    moved[act] = ACTIVE
    kept = np.zeros((len(q), 3))
    _carried_terms(moved, q, tree.theta, tree.d, tree.revolute, kept)
    return moved, kept


@njit(cache=True, nogil=True)
def _carried_terms(moved: np.ndarray, q: np.ndarray, theta: np.ndarray, d: np.ndarray, revolute: np.ndarray,
                   kept: np.ndarray) -> None:  # pragma: no cover - compiled
    for j in range(q.shape[0]):
        if moved[j] == CARRIED:
            th = theta[j] + q[j] if revolute[j] else theta[j]
            kept[j, 0], kept[j, 1] = math.cos(th), math.sin(th)
            kept[j, 2] = d[j] if revolute[j] else d[j] + q[j]


@njit(cache=True, nogil=True)
def fill_check_order(k: int, order: np.ndarray) -> None:  # pragma: no cover - compiled
    """``order[:k]``: the postures 0..k-1 of a segment coarse to fine, the end first, then the
    middle, the quarters, ... (posture i ranked by the trailing zeros of i + 1). A segment that
    is blocked anywhere on a stretch of postures is found so in few checks; a free one is
    checked whole in any order."""
    order[0] = k - 1
    n, stride = 1, 1
    while 2 * stride < k:
        stride *= 2
    while stride >= 1:
        for m in range(stride, k, 2 * stride):
            order[n] = m - 1
            n += 1
        stride //= 2


def check_order(k: int) -> np.ndarray:
    """The k postures of a segment in the order :func:`fill_check_order` checks them."""
    order = np.empty(k, dtype=np.int64)
    fill_check_order(k, order)
    return order


@njit(cache=True, nogil=True)
def scan_segment(a: np.ndarray, b: np.ndarray, k: int, order: np.ndarray, pos: int, pending: int,
                 seg: SegmentArrays, tree: TreeArrays, sc: SceneArrays) -> tuple[int, int]:  # pragma: no cover
    """Check the postures ``pos, pos + 1, ...`` of the k on segment a-b (active joints ``act``
    of q, the other joints as q has them) until one is not free; with an ``order`` (k,), the
    postures ``order[pos], order[pos + 1], ...`` (else ``order`` is empty).

    ``seg.Tbuf`` (1, n+1, 4, 4) holds q's frames; only the frames the active joints move
    are rebuilt (``seg.moved``, ``seg.kept``: see :func:`moved_frames`), with the FK's own
    routine, so they are bitwise ``fk``'s; the limits are the tree's.
    ``pending``: FCL's answer for posture ``pos`` when the last call stopped there (1 collides,
    0 free, -1 none). Returns (position, verdict): (k, 0) when all are free; (i, PROVEN_HIT) when
    the posture at position i is outside the limits or collides; (i, rows for FCL) or
    (i, NON_FINITE) when the screening cannot decide it (its rows and poses are in the
    screening's buffers).
    """
    q, act, Tbuf, moved, kept = seg.q, seg.act, seg.Tbuf, seg.moved, seg.kept
    lo, hi, C, theta, d = tree.lo, tree.hi, tree.const, tree.theta, tree.d
    revolute, parents = tree.revolute, tree.parents
    if pending == 1:
        return pos, PROVEN_HIT
    if pending == 0:
        pos += 1
    n = q.shape[0]
    ordered = order.shape[0] > 0
    while pos < k:
        _posture(a, b, order[pos] if ordered else pos, k, q, act)
        if not _inside(q, lo, hi):
            return pos, PROVEN_HIT
        for j in range(n):
            if moved[j] == ACTIVE:
                joint_frame(Tbuf, ZERO, parents[j] + 1, j + 1, C[j], theta[j], d[j], q[j], revolute[j])
            elif moved[j] == CARRIED:
                frame_of(Tbuf, 0, parents[j] + 1, j + 1, C[j], kept[j, 0], kept[j, 1], kept[j, 2])
        v = screen(Tbuf, ZERO, sc)
        if v != 0:
            return pos, v
        pos += 1
    return k, 0


@njit(cache=True, nogil=True)
def counted_checks(a: np.ndarray, b: np.ndarray, k: int, order: np.ndarray, free: int, q: np.ndarray,
                   act: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> int:  # pragma: no cover - compiled
    """The collision checks the plain loop counts for segment a-b when its first ``free``
    postures (in ``order``, when not empty) are free: it checks them in chunks (FIRST_CHUNK,
    then doubling) up to the chunk that holds the first blocked one, and counts the postures of
    those chunks within the limits."""
    end = k
    if free < k:
        done, size = 0, FIRST_CHUNK
        while done + size <= free:
            done, size = done + size, 2 * size
        end = min(k, done + size)
    count = 0
    ordered = order.shape[0] > 0
    for i in range(end):
        _posture(a, b, order[i] if ordered else i, k, q, act)
        if _inside(q, lo, hi):
            count += 1
    return count


@njit(cache=True, nogil=True)
def _begin(tq: np.ndarray, tn: int, x: np.ndarray, whole: bool, step: float, res: float, seg_a: np.ndarray,
           seg_b: np.ndarray, st: np.ndarray, order: np.ndarray) -> int:  # pragma: no cover - compiled
    """Start growing the tree (nodes tq[:tn]) toward x: the segment from its nearest node to x
    (``whole``) or to at most ``step`` from that node, whose check order then goes in ``order``
    (empty: checked in turn).
    Returns the nearest node when x already is one (no segment), else -1 (the segment set up
    in seg_a, seg_b and st)."""
    near = nearest(tq, tn, x)
    span = 0.0
    for j in range(x.shape[0]):
        span = max(span, abs(x[j] - tq[near, j]))
    if span < 1e-12:
        return near
    for j in range(x.shape[0]):
        seg_a[j] = tq[near, j]
        seg_b[j] = x[j] if whole or span <= step else tq[near, j] + (x[j] - tq[near, j]) * (step / span)
    st[NEAR] = near
    st[K] = n_postures(seg_a, seg_b, res)
    if not whole and order.shape[0] > 0:
        fill_check_order(st[K], order)
    st[POS], st[PENDING], st[STAGE] = 0, -1, SCAN
    return -1


@njit(cache=True, nogil=True)
def connect_run(samples: np.ndarray, st: np.ndarray, trees: ConnectTrees, work: ConnectWork, lim: ConnectLimits,
                seg: SegmentArrays, tree: TreeArrays, sc: SceneArrays) -> int:  # pragma: no cover - compiled
    """RRT-Connect extensions from the state ``st`` (see :func:`new_state`) until the trees join
    or something is needed from the caller; returns a RUN_* code.

    Each extension draws ``samples[st[IT]]`` and grows tree a toward it by at most ``step``
    (trapped when any posture on the way is not free); when it moved, tree b grows toward a's
    new node as far as the way is free, and the trees join when it gets there; then a and b
    swap. A grown segment adds a node every ``every`` postures and at its end. The budget
    ``budget`` counts the nodes added (an extension adding none counts 1, a connection adding
    none 0); ``st[CHECKS]`` counts the collision checks as the plain loop does. The trees'
    nodes are ``start_q[:st[N_START]]`` (the start posture's active joints first) and
    ``goal_q[:st[N_GOAL]]``, their parents -1 at a root. On RUN_JOINED, ``st[JOIN_START]`` and
    ``st[JOIN_GOAL]`` are the nodes that meet; on RUN_FCL, ``st[VERDICT]`` is the screening's
    rows for posture ``st[POS]`` of the segment seg_a-seg_b; on RUN_FULL a tree needs room for
    ``st[K]`` more nodes. ``seg``, ``tree``, ``sc``: as :func:`scan_segment` takes them.
    """
    start_q, start_parent, goal_q, goal_parent = trees.start_q, trees.start_parent, trees.goal_q, trees.goal_parent
    x, seg_a, seg_b, order = work.x, work.seg_a, work.seg_b, work.order
    step, res, every, budget = lim.step, lim.res, lim.every, lim.budget
    q, act, lo, hi = seg.q, seg.act, tree.lo, tree.hi
    while True:
        phase = st[PHASE]
        a_goal = st[A_IS_GOAL] == 1
        if phase == IDLE:
            if st[WORK] >= budget:
                return RUN_BUDGET
            if st[IT] >= samples.shape[0]:
                return RUN_SAMPLES
            x[:] = samples[st[IT]]
            st[IT] += 1
            near = (_begin(goal_q, st[N_GOAL], x, NO, step, res, seg_a, seg_b, st, order) if a_goal
                    else _begin(start_q, st[N_START], x, NO, step, res, seg_a, seg_b, st, order))
            if near < 0:
                st[PHASE] = EXTEND
                continue
            new, added = near, 0
        else:
            k = st[K]
            seg_order = order[:k] if phase == EXTEND else order[:0]      # a connection: in order
            if st[STAGE] == SCAN:
                pos, v = scan_segment(seg_a, seg_b, k, seg_order, st[POS], st[PENDING], seg, tree, sc)
                st[PENDING], st[POS] = -1, pos
                if v == NON_FINITE:
                    return RUN_NON_FINITE
                if v > 0:
                    st[VERDICT] = v
                    return RUN_FCL
                st[FREE] = pos
                st[CHECKS] += counted_checks(seg_a, seg_b, k, seg_order, pos, q, act, lo, hi)
                st[STAGE] = ADD
            free = st[FREE]
            grow_goal = a_goal if phase == EXTEND else not a_goal
            if phase == EXTEND and free < k:
                new, added = -1, 0                     # trapped (Kuffner & LaValle)
            else:
                tq = goal_q if grow_goal else start_q
                tp = goal_parent if grow_goal else start_parent
                tn = st[N_GOAL] if grow_goal else st[N_START]
                if tn + free + 1 > tq.shape[0]:
                    return RUN_FULL
                last, added, at = st[NEAR], 0, -1
                i = every - 1
                while True:                            # a node every ``every`` postures, and the last
                    if i < free:
                        at = i
                    elif free > 0 and at != free - 1:
                        at = free - 1
                    else:
                        break
                    _posture(seg_a, seg_b, at, k, q, act)
                    for u in range(act.shape[0]):
                        tq[tn, u] = q[act[u]]
                    tp[tn] = last
                    last, tn, added = tn, tn + 1, added + 1
                    i += every
                if grow_goal:
                    st[N_GOAL] = tn
                else:
                    st[N_START] = tn
                st[PHASE] = IDLE
                if phase == CONNECT:
                    st[WORK] += added
                    if added and free == k:            # joined: b reached a's new node
                        st[JOIN_START], st[JOIN_GOAL] = (last, st[NEW]) if a_goal else (st[NEW], last)
                        return RUN_JOINED
                    st[A_IS_GOAL] = 1 - st[A_IS_GOAL]
                    continue
                new = last if added else -1
            st[PHASE] = IDLE
        # the extension is done: then connect tree b to its new node
        st[WORK] += max(1, added)
        if new < 0:
            st[A_IS_GOAL] = 1 - st[A_IS_GOAL]
            continue
        st[NEW] = new
        x[:] = goal_q[new] if a_goal else start_q[new]
        near = (_begin(start_q, st[N_START], x, YES, step, res, seg_a, seg_b, st, order) if a_goal
                else _begin(goal_q, st[N_GOAL], x, YES, step, res, seg_a, seg_b, st, order))
        if near < 0:
            st[PHASE] = CONNECT
            continue
        st[JOIN_START], st[JOIN_GOAL] = (near, new) if a_goal else (new, near)    # a's node already in b
        return RUN_JOINED
