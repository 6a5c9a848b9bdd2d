"""The complete agent: a bidirectional RRT-Connect toward the postures that reach the target.

RRT-Connect (Kuffner & LaValle 2000, "RRT-Connect: An efficient approach to single-query path
planning", ICRA) grows two trees and tries to join them at every step; it is probabilistically
complete: if a collision-free path exists, the chance of missing it goes to zero as the trees
grow. Here it runs in the task's active joint space (the other joints keep their values) from
the stuck posture, and the trajectory that led there, to the SET of collision-free inverse-
kinematics goal postures (the goal tree has one root per posture, ``PlannerState.goal_postures``).
The path found is shortened by seeded random shortcutting and handed back to the greedy planner,
which makes the final approach itself.

With the checker's compiled screening (``ScreeningChecker.screen_arrays``) the extensions run
in one compiled call (:func:`kinematics.planning.connect_kernels.connect_run`: nearest
neighbour, steering, the segment's postures, their FK and their screening), which comes back
only for the postures the screening cannot decide, which the checker's FCL judges, for more
samples, or when the trees join; the samples are drawn from the plan's Generator in batches,
and the draws a run did not use are given back, so the Generator moves on exactly as one draw
per extension would. The collision checks are counted as a plain loop would count them that
checks each segment's postures in a few calls of doubling size (a run toward a far node is
usually blocked early, so most of its postures need no check; ``counted_checks``). The plain
loop itself is the tests' reference (``tests/kinematics/plain_reference.py``). An extension's
edge, and a shortcut, where only whether the whole edge is free matters, are checked coarse to
fine (its end, its middle, its quarters, ...: ``check_order``), so a blocked one is found in
few postures; a connection, which keeps the free part of its run, in turn.
The budget is counted in work (tree extensions), never in time, and every random draw comes
from the plan's Generator.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from kinematics.errors import check_finite_number, check_int
from kinematics.model import ArticulatedModel
from kinematics.planning.connect_kernels import (
    CHECKS,
    IT,
    JOIN_GOAL,
    JOIN_START,
    N_GOAL,
    N_START,
    PENDING,
    RUN_FCL,
    RUN_FULL,
    RUN_JOINED,
    RUN_NON_FINITE,
    RUN_SAMPLES,
    VERDICT,
    WORK,
    ConnectLimits,
    ConnectTrees,
    ConnectWork,
    K,
    SegmentArrays,
    check_order,
    connect_run,
    counted_checks,
    moved_frames,
    n_postures,
    new_state,
    scan_segment,
)
from kinematics.planning.contracts import PlannerState, Proposal, ScreeningChecker
from kinematics.planning.motion import interpolate
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT

SAMPLE_BATCH = 256   # samples drawn per compiled run (the unused ones are given back to the Generator)


class _Tree:
    """Nodes (active joints only) and their parents (-1 for a root), grown in place."""

    def __init__(self, roots: np.ndarray) -> None:
        roots = np.atleast_2d(roots)
        self.q = np.empty((max(64, 2 * len(roots)), roots.shape[1]))
        self.q[:len(roots)] = roots
        self.parent = np.full(len(self.q), -1)
        self.n = len(roots)

    def reserve(self, more: int) -> None:
        """Room for ``more`` nodes after the n there are (the arrays double as needed)."""
        while self.n + more > len(self.q):
            self.q = np.vstack([self.q, np.empty_like(self.q)])
            self.parent = np.concatenate([self.parent, np.full(len(self.parent), -1)])

    def branch(self, i: int) -> np.ndarray:
        """The nodes from node i back to its root, i first."""
        out = [i]
        while self.parent[out[-1]] >= 0:
            out.append(int(self.parent[out[-1]]))
        return self.q[out]


def _spaced(trail: np.ndarray, gap: float) -> np.ndarray:
    """Indices of the trail's postures at least ``gap`` apart along it (infinity norm of the
    joint steps added up), the first and the last always."""
    step = np.zeros(len(trail))
    if len(trail) > 1:
        step[1:] = np.abs(np.diff(trail, axis=0)).max(axis=1)
    along = np.cumsum(step)
    at = np.searchsorted(along, np.arange(0.0, along[-1], gap))    # sorted, each < len(trail)
    keep = at[np.r_[True, at[1:] != at[:-1]]] if len(at) else at       # np.unique of a sorted array
    last = len(trail) - 1
    return keep if len(keep) and keep[-1] == last else np.append(keep, np.int64(last))


_CHOICE_FLOYD = 10_000    # Generator.choice draws a sample without replacement by Floyd's
                          # algorithm up to this population (a tail shuffle above it)
_WORD = 0xFFFFFFFF


class ShortcutPairs:
    """``np.sort(rng.choice(n, 2, replace=False))`` for n <= _CHOICE_FLOYD, from 32-bit words
    drawn in batches: the same pairs and, after :meth:`close`, the same Generator state.

    numpy's Generator.choice (replace=False, shuffle=True, no p) below its tail-shuffle size
    draws by Floyd's algorithm a = U[0, n-2], b = U[0, n-1] (n - 1 when b == a), then shuffles
    the two with one U[0, 1]; each U[0, r] is Lemire's bounded draw from one next_uint32 (more
    on a rejection), as ``rng.integers(0, 2**32, dtype=np.uint32)`` draws one word each. The
    words not used are given back at :meth:`close` (the state restored and as many words drawn
    as were used), as :class:`_Compiled` gives back its samples. Checked against numpy's own
    draws in tests/kinematics (test_connect_pairs)."""

    BATCH = 192      # 3 words per attempt, the default 60 attempts + rejections

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng, self.saved = rng, rng.bit_generator.state
        self.words: list[int] = []
        self.used = 0

    def _word(self) -> int:
        if self.used == len(self.words):
            self.words += self.rng.integers(0, 2**32, size=self.BATCH, dtype=np.uint32).tolist()
        w = self.words[self.used]
        self.used += 1
        return w

    def _bounded(self, r: int) -> int:
        """U[0, r], 0 < r < 2**32 - 1: numpy's buffered_bounded_lemire_uint32."""
        ex = r + 1
        m = self._word() * ex
        left = m & _WORD
        if left < ex:
            threshold = (_WORD - r) % ex
            while left < threshold:
                m = self._word() * ex
                left = m & _WORD
        return m >> 32

    def sorted_pair(self, n: int) -> tuple[int, int]:
        a = self._bounded(n - 2) if n > 2 else 0
        b = self._bounded(n - 1)
        if b == a:
            b = n - 1
        self._bounded(1)                  # the shuffle of the two: the sort undoes it
        return (a, b) if a < b else (b, a)

    def close(self) -> None:
        """Give back the words not used: the Generator moves on as by the draws made."""
        self.rng.bit_generator.state = self.saved
        if self.used:
            self.rng.integers(0, 2**32, size=self.used, dtype=np.uint32)


class ConnectEscape:
    """RRT-Connect from the stuck posture to the collision-free IK goal postures.

    It acts when the cheaper agents have failed (``default_policy``'s final agent). Its goal tree
    is kept from one search to the next within a plan (reset by ``begin``). It declines when
    there is no collision-free goal posture, and when its node budget is spent, which it tells
    the planner (``PlannerState.spend("max_nodes")``: the plan then ends with BUDGET_SPENT).

    Parameters
    ----------
    max_nodes : tree extensions per search; None takes the plan's ``PlannerSettings.node_budget``
    extend : the longest tree edge, in units of the planner's step (infinity norm)
    shortcuts : random shortcut attempts on the path found
    handover : the path is handed back up to its first posture with D at most this [m], so
        the greedy planner makes the final approach; once the plan has been that close, the
        whole path to the goal posture is handed back
    attempts : how often it may act per episode
    """

    name = "rrt_connect"

    def __init__(self, max_nodes: int | None = None, extend: float = 6.0, shortcuts: int = 60,
                 handover: float = 0.05, attempts: int = 1) -> None:
        self.max_nodes = None if max_nodes is None else check_int("max_nodes", max_nodes, low=1)
        self.extend = check_finite_number("extend", extend, low=0.0, low_open=True)
        self.shortcuts = check_int("shortcuts", shortcuts, low=0)
        self.handover = check_finite_number("handover", handover, low=0.0)
        self.attempts = check_int("attempts", attempts, low=1)
        self._goal_tree: tuple[float, _Tree] | None = None     # (resolution, tree) of the current plan

    def begin(self) -> None:
        self._goal_tree = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_goal_tree"] = None
        return state

    def propose(self, state: PlannerState) -> Proposal | None:
        goals = state.goal_postures()
        if not len(goals):
            return None
        act = np.asarray(state.active)
        lo, hi = state.model.tree.qlim[act, 0], state.model.tree.qlim[act, 1]
        res = min(state.dq, state.motion_resolution or state.dq)
        reach = self.extend * state.dq
        budget = state.max_nodes if self.max_nodes is None else self.max_nodes
        # The goal tree is kept for the rest of the plan: the scene, the goal postures and the
        # joints that do not move stay the same, so its edges stay free and a later search goes
        # on growing it instead of starting again (the work of a failed search is not lost).
        if self._goal_tree is None or self._goal_tree[0] != res:
            self._goal_tree = (res, _Tree(goals[:, act]))
        # The start tree is rooted along the trajectory so far (postures an edge length apart,
        # the current one and the plan's start included): each is reached from here by walking
        # the trajectory back, and the greedy descent may have led into a pocket that an earlier
        # posture lies outside of (vs_ompl seed 4 scene 37: ~45 nodes instead of ~1900).
        trail = state.path[::-1, act]
        start, goal = _Tree(trail[_spaced(trail, reach)]), self._goal_tree[1]
        n_roots = start.n
        search = self._search(state, res)
        joined, timed_out = search.connect(start, goal, lo, hi, reach, budget)
        if timed_out:
            state.spend("max_seconds")
            return None
        if joined is None:
            state.spend("max_nodes")
            return None
        head = start.branch(joined[0])[::-1]        # from a trajectory posture: walk back to it first
        root = int(np.flatnonzero((trail == head[0]).all(axis=1))[0])
        path = np.vstack([trail[:root], head, goal.branch(joined[1])[1:]])
        path = self.shortcut(path, search.leads_free, state.rng)
        # Postures a greedy step (dq) apart, as the greedy planner's own: the trajectory's frames
        # (and the time the ergonomic scores give its motion) do not depend on which agent
        # moved; the planner checks the motions between them at its motion resolution.
        Q = _stepped(path, state.q, act, state.dq)
        Q = Q[:state.reachable_prefix(Q)]      # a tree edge walked backward is sampled anew
        if not len(Q):
            return None
        if state.best_distance > self.handover:          # the greedy planner takes it from there
            near = np.flatnonzero(state.objective(Q) <= self.handover)
            if len(near):
                Q = Q[:near[0] + 1]
        return Proposal(postures=Q, detail=f"RRT-Connect of {start.n + goal.n - len(goals) - n_roots} nodes to "
                                           f"{len(goals)} goal postures, {len(path)} waypoints after shortcuts")

    def _search(self, state: PlannerState, res: float) -> _Search:
        """The search of one proposal (the tests' plain reference replaces it)."""
        return _Search(state, res)

    def shortcut(self, path: np.ndarray, leads_free: Callable[[np.ndarray, np.ndarray], bool],
                 rng: np.random.Generator) -> np.ndarray:
        """Seeded random shortcutting, ``shortcuts`` attempts: join two random waypoints when
        ``leads_free`` says the segment between them is free.

        The pair of each attempt is ``np.sort(rng.choice(n, 2, replace=False))``; below
        _CHOICE_FLOYD waypoints it is drawn by :class:`ShortcutPairs`, the same values and Generator
        state at a tenth of the cost (most attempts are skipped, so the draws dominated)."""
        blocked: set[tuple[int, int]] = set()     # pairs found blocked on the current path
        pairs = ShortcutPairs(rng) if len(path) <= _CHOICE_FLOYD else None
        try:
            return self._shortcut_with(path, leads_free, rng, pairs, blocked)
        finally:
            if pairs is not None:
                pairs.close()

    def _shortcut_with(self, path: np.ndarray, leads_free: Callable[[np.ndarray, np.ndarray], bool],
                       rng: np.random.Generator, pairs: ShortcutPairs | None, blocked: set) -> np.ndarray:
        for _ in range(self.shortcuts):
            n = len(path)
            if n < 3 or len(blocked) == (n - 1) * (n - 2) // 2:     # nothing left to try
                break
            if pairs is not None:
                i, j = pairs.sorted_pair(n)
            else:
                i, j = (int(x) for x in np.sort(rng.choice(n, 2, replace=False)))
            if j - i < 2 or (i, j) in blocked:
                continue
            if leads_free(path[i], path[j]):
                path = np.vstack([path[:i + 1], path[j:]])
                blocked.clear()
            else:
                blocked.add((i, j))
        return path


class _Search:
    """The extensions and segment checks of one search, compiled: the screening in the kernels
    (``ScreeningChecker.screen_arrays``), the checker's FCL for the postures it leaves."""

    def __init__(self, state: PlannerState, res: float) -> None:
        self.tree = state.model.tree.arrays
        self.state, self.res, self.checker = state, res, state.checker
        self.act = np.asarray(state.active, dtype=np.int64)
        self.q = state.q.copy()
        self.T = state.model.tree.fk(self.q)       # the frames the active joints do not move stay these
        # the frames the active joints move, and of those the joints that are not active keep
        # their cos and sin: a frame costs no trigonometry unless its own joint moves
        self.seg = SegmentArrays(self.q, self.act, self.T, *moved_frames(self.tree, self.act, self.q))
        self.sc = self.checker.screen_arrays

    def _fcl(self, verdict: int) -> int:
        """FCL's answer (1 collides, 0 free) for the posture the screening left undecided."""
        if verdict == NON_FINITE:
            self.checker.check(self.T)            # raises the checker's InputError
        return int(self.checker.fcl_rows_collide(verdict))

    def leads_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
        k, pos, pending = n_postures(a, b, self.res), 0, -1
        order = check_order(k)                    # only whether all are free matters
        while True:
            pos, v = scan_segment(a, b, k, order, pos, pending, self.seg, self.tree, self.sc)
            if v == 0 or v == PROVEN_HIT:
                break
            pending = self._fcl(v)
        self.state.count_checks(counted_checks(a, b, k, order, pos, self.q, self.act, self.tree.lo, self.tree.hi))
        return pos == k

    def connect(self, start: _Tree, goal: _Tree, lo: np.ndarray, hi: np.ndarray, step: float,
                budget: int) -> tuple[tuple[int, int] | None, bool]:
        """Grow the trees until they join or ``budget`` nodes are added, in compiled runs of
        extensions: ((start node, goal node) or None, whether the plan's time ran out)."""
        state, rng, m = self.state, self.state.rng, len(self.act)
        st = new_state(start.n, goal.n)
        order = np.empty(math.ceil(step / self.res) + 1, dtype=np.int64)     # an extension's check order
        work = ConnectWork(np.empty(m), np.empty(m), np.empty(m), order)
        lim = ConnectLimits(step, self.res, max(1, int(step / self.res)), budget)
        code, timed_out, saved = RUN_SAMPLES, False, None
        while True:
            if code == RUN_SAMPLES:
                if state.out_of_time():
                    timed_out = True
                    break
                saved = rng.bit_generator.state
                samples = rng.uniform(lo, hi, size=(max(1, min(SAMPLE_BATCH, budget - int(st[WORK]))), m))
                st[IT] = 0
            elif code == RUN_FCL:
                st[PENDING] = self._fcl(int(st[VERDICT]))
            elif code == RUN_NON_FINITE:
                st[PENDING] = self._fcl(NON_FINITE)
            elif code == RUN_FULL:
                start.reserve(int(st[K]) + 1)
                goal.reserve(int(st[K]) + 1)
            else:
                break
            trees = ConnectTrees(start.q, start.parent, goal.q, goal.parent)     # reserve may reallocate
            code = connect_run(samples, st, trees, work, lim, self.seg, self.tree, self.sc)
            start.n, goal.n = int(st[N_START]), int(st[N_GOAL])
        if saved is not None:                      # give back the draws not used: one per extension
            rng.bit_generator.state = saved
            rng.uniform(lo, hi, size=(int(st[IT]), m))
        state.count_checks(int(st[CHECKS]))
        if code == RUN_JOINED:
            return (int(st[JOIN_START]), int(st[JOIN_GOAL])), False
        return None, timed_out


class _Between:
    """What a search between two given postures reads of a plan: the model, its checker, the
    joints that move, the posture the others keep, the Generator; no time limit."""

    def __init__(self, model: ArticulatedModel, checker: ScreeningChecker, active: np.ndarray, q: np.ndarray,
                 rng: np.random.Generator) -> None:
        self.model, self.checker, self.active, self.q, self.rng = model, checker, active, q, rng
        self.checks = 0

    def out_of_time(self) -> bool:
        return False

    def count_checks(self, n: int) -> None:
        self.checks += int(n)


def connect_postures(model: ArticulatedModel, checker: ScreeningChecker, active: Sequence[int], a: np.ndarray,
                     b: np.ndarray, *, step: float,
                     resolution: float, rng: np.random.Generator, max_nodes: int = 2000,
                     extend: float = 6.0, shortcuts: int = 60) -> np.ndarray | None:
    """A collision-free way from posture a to posture b (both free, the same but for the
    ``active`` joints) by RRT-Connect in the active joints' space, shortcut as the escape agent's
    paths are: the postures after a, b last, no joint moving more than ``step`` at once, every
    motion between them checked at ``resolution`` [rad]; None when ``max_nodes`` extensions do
    not join the trees. All draws come from ``rng``."""
    act = np.asarray(sorted(int(j) for j in active), dtype=np.int64)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    state = _Between(model, checker, act, a.copy(), rng)
    search = _Search(state, min(step, resolution))
    lo, hi = model.tree.qlim[act, 0], model.tree.qlim[act, 1]
    start, goal = _Tree(a[act][None]), _Tree(b[act][None])
    joined, _ = search.connect(start, goal, lo, hi, extend * step, max_nodes)
    if joined is None:
        return None
    path = np.vstack([start.branch(joined[0])[::-1], goal.branch(joined[1])[1:]])
    path = ConnectEscape(shortcuts=shortcuts).shortcut(path, search.leads_free, rng)
    Q = _stepped(path, a, act, step)
    Q[-1] = b
    return Q


def _stepped(path: np.ndarray, q: np.ndarray, act: np.ndarray, step: float) -> np.ndarray:
    """The full postures (the others' joints at q) along waypoints ``path`` of the active joints
    ``act``, no joint moving more than ``step`` at once, the first waypoint left out."""
    out = [p for p0, p1 in zip(path[:-1], path[1:], strict=True) for p in interpolate(p0, p1, step)]
    Q = np.repeat(q[None], len(out), axis=0)
    Q[:, act] = out
    return Q
