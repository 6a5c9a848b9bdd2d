"""The paper's greedy planner: SOO (Fig. 1) and the modified SOO with interventions (Fig. 3).

From posture q the candidates are q +- dq for each active joint. Those outside the joint limits
or in collision are dropped, and the planner moves to the collision-free candidate whose
objective D is smallest, even when it is larger than now; it stops when D <= eps. A *local
minimum* is a selected posture that already lies on the trajectory (or no candidate is free):
plain SOO stops there, the modified SOO asks its co-operation policy for an intervention (a new
step length, new postures, a tabu set) and goes on.

The objective may carry several end effectors (paper 2.3.1): a hand to its target and the eyes'
line of sight to a gaze target, D = sum_k w_k e_k with e_k in metres (reach) or radians (gaze).

The planner never builds a scene or touches FCL: it asks a collision checker (OMPL's validity
checker), whose ``first_free(T, order)`` stops at the first free candidate in order of D; the
choice is the same as checking every candidate. Nothing is rebuilt per step. With
:class:`kinematics.scene.CollisionChecker` (its ``screen_inputs``) the greedy steps between two
local minima run in compiled runs (:mod:`kinematics.planning.greedy_kernels`): D of every
candidate from only the frames the terms read, then each candidate's frames built and screened
in order of D (only the pairs with a shape the step moves) until one is not proven in collision,
and the motion to it; a step the screening cannot decide is handed back to Python, where the
checker's FCL judges only the pairs the screening leaves.
"""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Sequence

import numpy as np

from kinematics.errors import check_finite_number, fail, is_int
from kinematics.model import ArticulatedModel, KinematicTree
from kinematics.model.fk_kernels import fk_batch, fk_masked, fk_over
from kinematics.planning.contracts import (
    DEFAULT_SETTINGS,
    Checker,
    InterventionEvent,
    PlannerSettings,
    PlannerState,
    PlanningProblem,
    PlanResult,
    PlanStatus,
    Policy,
    Proposal,
    Reach,
    posture_key,
)
from kinematics.planning.greedy_kernels import (
    RUN_AT,
    RUN_CHECKS,
    RUN_COUNT,
    RUN_INFO,
    RUN_MINIMUM,
    RUN_POS,
    RUN_PYTHON,
    RUN_STEPS,
    RUN_STOPPED,
    RUN_VERDICT,
    greedy_run,
    key_visited,
    shapes_moved,
)
from kinematics.planning.kernels import (
    candidate_distances,
    screen_in_order,
    screen_motion,
    sorted_candidates,
)
from kinematics.planning.objective import Objective
from kinematics.planning.prefix_kernels import motion_steps, scan_postures
from kinematics.planning.reach import ReachPostures, descent_rate, reach_radius
from kinematics.planning.walk_kernels import first_free_walk, walk
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT

RUN_BATCH = 64     # greedy steps per compiled run at most (the deadline is looked at between runs)


def _int_key(q: np.ndarray) -> np.ndarray:
    """``posture_key`` as (n,) int64, the rows of the planner's visited and tabu arrays."""
    return (q * 1e9).round().astype(np.int64)


_SHAPES_MOVED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _shapes_moved(tree: KinematicTree, shape_i: np.ndarray) -> np.ndarray:
    """``shapes_moved`` of a tree and a checker's packed shapes (shared per body), once per pair:
    every plan of a member in every design asks it. Never written to."""
    got = _SHAPES_MOVED.get(tree)
    if got is None or got[0] is not shape_i:
        got = _SHAPES_MOVED[tree] = (shape_i, shapes_moved(tree._moves, shape_i))
    return got[1]


class _Search:
    """The mutable state of one planning run."""

    def __init__(self, problem: PlanningProblem, checker: Checker, settings: PlannerSettings,
                 rng: np.random.Generator) -> None:
        model = problem.model
        self.model, self.tree, self.checker, self.settings, self.rng = model, model.tree, checker, settings, rng
        self.objective = Objective(model, problem.terms)
        self.q = self.tree.check_q(problem.q_start, "q_start")[0].copy()
        n = self.tree.n
        active = tuple(range(n)) if problem.active is None else tuple(problem.active)
        for j in active:
            if not is_int(j) or not 0 <= j < n:
                raise fail("active", active, f"expected joint indices in 0..{n - 1}")
        if not active or len(set(active)) != len(active):
            raise fail("active", active, "expected at least one joint, each once")
        self.active = tuple(int(j) for j in sorted(active))
        self.lo, self.hi = self.tree.qlim[:, 0], self.tree.qlim[:, 1]
        self.dq = self.base_dq = settings.step
        self.T = self.tree.fk(self.q[None])[0]
        self.path = [self.q.copy()]
        self._path_rows = np.zeros((0, n))        # np.array(self.path) as of the last state()
        self.dist_path = [float(self.objective.distances(self.T[None])[0])]
        self._vkeys = np.empty((256, n), dtype=np.int64)      # the visited keys as integers, in order
        self._vkeys[0] = _int_key(self.q)
        self._n_v = 1
        self.tabu: set[bytes] = set()
        self._tabu_keys = np.zeros((0, n), dtype=np.int64)      # the tabu keys as integers
        self._cands: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        # buffers of the compiled candidate step, built once
        self._need = np.ascontiguousarray(self.tree.ancestors[self.objective._frame].any(axis=0))
        self._scratch = np.empty((1, n + 1, 4, 4))
        self._keep = np.empty(2 * n, dtype=np.int64)
        self._D = np.empty(2 * n)
        self._order = np.empty(2 * n, dtype=np.int64)
        self._Ds = np.empty(2 * n)
        self._arange = np.arange(64, dtype=np.int64)
        self._Tout = np.empty((1, n + 1, 4, 4))
        self._Tm = np.empty((1, n + 1, 4, 4))
        self._runQ = np.empty((RUN_BATCH, n))
        self._runD = np.empty(RUN_BATCH)
        self._info = np.zeros(RUN_INFO, dtype=np.int64)
        self._cs = np.empty((n, 3))
        self._qkey = np.empty(n, dtype=np.int64)
        inputs = getattr(checker, "screen_inputs", None)
        self._screen_inputs = None if inputs is None else inputs()
        if self._screen_inputs is not None:
            self._smoved = _shapes_moved(self.tree, self._screen_inputs[1])
        self.best = self.dist_path[0]
        self.n_checks = 0
        self.n_interventions = 0
        self.events: list[dict] = []
        self._free_walk: tuple | None = None     # (walk, q, checks) of the last first_free_walk found
        self.open: list[dict] = []       # events waiting to learn whether they helped
        self.deadline: float | None = None
        self.restore_step = False
        rate = descent_rate(model, problem.terms, self.active, self.q)
        self.max_steps = settings.step_budget(self.dist_path[0], rate)
        self.n_greedy = 0                # greedy steps taken: what max_steps bounds
        self.max_nodes = settings.node_budget(len(self.active))
        self.reach = ReachPostures(model, self.objective.terms, self.active, self.q, settings.eps, rng)
        self._start_ok: bool | None = None   # the start posture free (_start_free)
        self.spent: str | None = None    # the budget an agent ran out of at this minimum
        self.budget: str | None = None   # the budget the plan ran out of

    def goal_postures(self) -> np.ndarray:
        return self.reach.goals(self.free, masked=True)

    def ran_out(self, budget: str) -> PlanStatus:
        self.budget = budget
        return PlanStatus.BUDGET_SPENT

    def spend(self, budget: str) -> None:
        self.spent = budget

    # ---- services for interventions
    def free(self, Q: np.ndarray, T: np.ndarray | None = None, moved: np.ndarray | None = None,
             base: np.ndarray | None = None) -> np.ndarray:
        """Whether each posture Q (N, n) lies within the limits and is collision-free; T, their
        frames when the caller has them (else built here). ``moved`` (n+1,) bool, with T or
        ``base``: the frames that may differ from the plan's start posture's, given only when the
        others are bitwise the start's (the goal postures); a checker with ``_check_moved`` then
        screens only the pairs with a shape on those frames, the others free as at the start
        (which is checked once). ``base`` (n+1, 4, 4), instead of T: the start's frames, the
        postures' being these with the ``moved`` ones built (with ``_check_over`` each posture's
        built and screened in turn, never all written out). The same verdicts and checks
        counted either way."""
        inside = np.all((Q >= self.lo) & (Q <= self.hi), axis=1)
        out = np.zeros(len(Q), dtype=bool)
        if inside.any():
            masked = None if moved is None else getattr(self.checker, "_check_moved", None)
            if base is not None and T is None:
                rows = np.ascontiguousarray(Q if inside.all() else Q[inside])     # the goals: all inside
                over = getattr(self.checker, "_check_over", None)
                if masked is not None and over is not None and self._start_free():
                    self.n_checks += len(rows)
                    out[inside] = ~over(self.tree, base, rows, moved).in_collision
                    return out
                T = np.empty((len(rows), self.tree.n + 1, 4, 4))
                fk_over(base, self.tree._const, self.tree._theta, self.tree._d, self.tree._revolute,
                        self.tree.parents, rows, np.ascontiguousarray(moved[1:]), T)
            elif T is None:      # rows within the limits are finite: only the layout is checked
                rows = Q[inside]
                T = (fk_batch(self.tree.base, self.tree._const, self.tree._theta, self.tree._d, self.tree._revolute,
                              self.tree.parents, rows)
                     if rows.dtype == np.float64 and rows.ndim == 2 and rows.shape[1] == self.tree.n
                     else self.tree.fk(rows))
            elif not inside.all():
                T = T[inside]
            if masked is not None and self._start_free():
                report = masked(T, moved)
            else:
                report = self.checker.check(T)
            self.n_checks += int(inside.sum())
            out[inside] = ~report.in_collision
        return out

    def _start_free(self) -> bool:
        """Whether the start posture is collision-free (not counted: the plan checked it)."""
        if self._start_ok is None:
            self._start_ok = not self.checker.check(self.tree.fk(self.path[0])).in_collision[0]
        return self._start_ok

    def path_array(self) -> np.ndarray:
        """``np.array(self.path)``, kept: the path only grows, so the rows added since the last
        call are stacked onto the last array. Shared: callers copy before writing."""
        done = self._path_rows
        if len(done) < len(self.path):
            done = self._path_rows = np.concatenate([done, np.array(self.path[len(done):])])
        return done

    def state(self) -> PlannerState:
        return PlannerState(step=len(self.path) - 1, q=self.q.copy(), path=self.path_array().copy(),
                            distances=np.array(self.dist_path), distance=self.dist_path[-1],
                            best_distance=self.best, dq=self.dq, base_dq=self.base_dq, active=self.active,
                            model=self.model, terms=self.objective.terms, eps=self.settings.eps,
                            rng=self.rng, motion_resolution=self.settings.motion_resolution, _search=self,
                            interventions_left=self.settings.max_interventions - self.n_interventions)

    # ---- the greedy step (paper Fig. 1)
    def greedy(self):
        """The selected candidate as (q, frames, D), or None when no candidate is free.

        D of every candidate comes from a compiled call that builds only the frames the terms
        read; the full frames are built only for the candidates checked, in order of D, so the
        choice and the count of checks are those of building them all. With the checker's
        compiled screening the steps run in :meth:`descend`; this one takes the steps it hands
        back (a NaN D, which numpy orders) and the steps of checkers without it.
        """
        joints, deltas = self._candidates()
        tree, ob = self.tree, self.objective
        fused = self._screen_inputs is not None
        count = sorted_candidates(self.T, self.q, joints, deltas, self.lo, self.hi, tree._const, tree._theta,
                                  tree._d, tree._revolute, tree.parents, tree._moves, self._need, ob._kind,
                                  ob._frame, ob._offset, ob._direction, ob._target, ob._weights, self._scratch,
                                  self._keep, self._D, self._order, self._Ds)
        if count < 0:                                   # a NaN D: numpy's order
            count = candidate_distances(
                self.T, self.q, joints, deltas, self.lo, self.hi, tree._const, tree._theta, tree._d, tree._revolute,
                tree.parents, tree._moves, self._need, ob._kind, ob._frame, ob._offset, ob._direction, ob._target,
                ob._weights, self._scratch, self._keep, self._D)
            pos = np.argsort(self._D[:count], kind="stable")
            order, D = self._keep[:count][pos], self._D[:count][pos]
        else:
            order, D = self._order[:count], self._Ds[:count]     # candidates in order of D
        if count == 0:
            return None
        if self.tabu:
            # posture_key of each candidate, vectorised: q's key with the moved joint's replaced
            cj = joints[order]
            keys = np.tile(np.round(self.q * 1e9).astype(np.int64), (len(order), 1))
            keys[np.arange(len(order)), cj] = np.round((self.q[cj] + deltas[order]) * 1e9).astype(np.int64)
            tabu = (keys[:, None, :] == self._tabu_keys[None, :, :]).all(axis=2).any(axis=1)
            order, D = order[~tabu], D[~tabu]
            if len(order) == 0:
                return None
        if fused:
            return self._fused_pick(joints, deltas, order, D)
        at, batch = 0, 16
        while at < len(order):
            ks = order[at:at + batch]
            Tc = tree.fk_candidates(self.T, self.q, joints[ks], deltas[ks])
            i, checked = self.checker.first_free(Tc, self._arange[:len(ks)])
            self.n_checks += checked
            if i >= 0 and self._motion_free(joints[ks[i]], deltas[ks[i]]):
                k = ks[i]
                q = self.q.copy()
                q[joints[k]] += deltas[k]
                return q, Tc[i], float(D[at + i])
            at += checked                               # all collide, or blocked on the way: on
            batch = min(2 * batch, 64)
        return None

    def _fused_pick(self, joints: np.ndarray, deltas: np.ndarray, order: np.ndarray, D: np.ndarray,
                    pos: int = -1, verdict: int = 0, at: int = 0):
        """The greedy pick with each candidate built and screened in one compiled loop (a checker
        with ``screen_inputs``), FCL only for the rows the screening leaves, then the motion to a
        free one checked; the same choice and count of checks as :meth:`greedy`'s batches.
        ``pos, verdict``: the answer of the screening from ``at`` when a compiled call gave it."""
        tree = self.tree
        while at < len(order):
            if pos < 0:
                pos, verdict = screen_in_order(self.T, self.q, joints, deltas, order, at, tree._const, tree._theta,
                                               tree._d, tree._revolute, tree.parents, tree._moves,
                                               self._Tout, *self._screen_inputs)
            self.n_checks += min(pos + 1, len(order)) - at
            if pos == len(order):
                return None
            if verdict == NON_FINITE:
                self.checker.check(self._Tout)              # raises the checker's InputError
            k = order[pos]
            if ((verdict == 0 or not self.checker.fcl_rows_collide(verdict))
                    and self._motion_free(joints[k], deltas[k])):
                q = self.q.copy()
                q[joints[k]] += deltas[k]
                return q, self._Tout[0].copy(), float(D[pos])
            at, pos = pos + 1, -1
        return None

    def _candidates(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint and delta of each candidate (+dq, -dq per active joint), built once per dq (the
        step agents switch between a few)."""
        cand = self._cands.get(self.dq)
        if cand is None:
            act = np.asarray(self.active, dtype=np.int64)
            cand = self._cands[self.dq] = np.repeat(act, 2), np.tile([self.dq, -self.dq], len(act))
        return cand

    def _motion_free(self, joint: int, delta: float) -> bool:
        """Whether moving one joint by delta from q stays free at the motion resolution."""
        res = self.settings.motion_resolution
        if res is None or abs(delta) <= res:
            return True
        k = math.ceil(abs(delta) / res - 1e-9)
        between = delta * np.arange(1, k) / k
        if self._screen_inputs is not None:            # compiled: FCL only for what screening leaves
            self.n_checks += k - 1
            tree, at = self.tree, 0
            while True:
                i, v = screen_motion(self.T, self.q, joint, between, at, tree._const, tree._theta, tree._d,
                                     tree._revolute, tree.parents, tree._moves, self._Tm, *self._screen_inputs)
                if i == len(between):
                    return True
                if v == NON_FINITE:
                    self.checker.check(self._Tm)        # raises the checker's InputError
                if v == PROVEN_HIT or self.checker.fcl_rows_collide(v):
                    return False
                at = i + 1
        Tm = self.tree.fk_candidates(self.T, self.q, np.full(k - 1, joint), between)
        self.n_checks += k - 1
        return not self.checker.check(Tm).in_collision.any()

    def first_free_walk(self, U: np.ndarray, q: np.ndarray, act: np.ndarray, magnitude: float,
                        dq: float) -> tuple[int, np.ndarray | None] | None:
        """The posture perturbation's tries in one compiled loop
        (:func:`kinematics.planning.walk_kernels.walk_tries`): the first row of U whose walk is
        free and ends off the trajectory and that walk, (-1, None) if none; None without the
        checker's compiled screening. Checks counted as :meth:`free_motion_prefix` counts them;
        :meth:`apply` counts the walk's again but does not check it again."""
        if self._screen_inputs is None:
            return None
        res = self.settings.motion_resolution
        found, checks, own = first_free_walk(U, q, act, magnitude, dq, -1.0 if res is None else res, self.lo,
                                             self.hi, self.tree, self._Tm, self._vkeys[:self._n_v],
                                             self._screen_inputs, self.checker)
        self.n_checks += checks
        if found < 0:
            return -1, None
        W = walk(U[found], q, act, self.lo[act], self.hi[act], magnitude, dq)
        self._free_walk = (W, self.q, own)
        return found, W

    def free_motion_prefix(self, Q: np.ndarray, start: np.ndarray | None = None) -> int:
        """How many postures of the segment Q, moving on from ``start`` (default q), can be
        reached without leaving the free space (each within limits, collision-free, motions
        checked at the motion resolution).

        The count of checks is that of checking every posture of Q within the limits, then every
        motion up to the first posture that is not free; with the checker's compiled screening
        they are checked in order only up to the first that is blocked (:func:`scan_postures`).
        """
        start = self.q if start is None else start
        if self._screen_inputs is None:
            return self._free_motion_prefix_plain(Q, start)
        Q = np.ascontiguousarray(Q, dtype=float)
        self.n_checks += int(np.all((Q >= self.lo) & (Q <= self.hi), axis=1).sum())
        q0 = np.ascontiguousarray(start, dtype=float)
        n = self._scan(Q, q0, None)
        res = self.settings.motion_resolution
        if res is None or n == 0:
            return n
        k = motion_steps(Q[:n], q0, res)
        self.n_checks += int((k - 1).sum())
        return n if k.max() <= 1 else self._scan(Q[:n], q0, k)

    def _scan(self, Q: np.ndarray, q0: np.ndarray, k: np.ndarray | None) -> int:
        """The index of the first posture of Q (k None) or of the first motion to one (k: the
        motions' steps) that is blocked, len(Q) if none; FCL for what the screening leaves."""
        tree = self.tree
        i, j, pending = 0, 0, -1
        steps = np.ones(len(Q), dtype=np.int64) if k is None else k
        while True:
            i, j, v = scan_postures(Q, q0, steps, self.lo, self.hi, tree.base, tree._const, tree._theta, tree._d,
                                    tree._revolute, tree.parents, self._Tm, k is not None, i, j, pending,
                                    *self._screen_inputs)
            if v == 0 or v == PROVEN_HIT:
                return i
            if v == NON_FINITE:
                self.checker.check(self._Tm)          # raises the checker's InputError
            pending = int(self.checker.fcl_rows_collide(v))

    def _free_motion_prefix_plain(self, Q: np.ndarray, start: np.ndarray) -> int:
        """:meth:`free_motion_prefix` with the checker's own ``check`` (any checker)."""
        ok = self.free(Q)
        bad = np.flatnonzero(~ok)
        n = len(Q) if not len(bad) else int(bad[0])
        res = self.settings.motion_resolution
        if res is None or n == 0:
            return n
        prev = np.vstack([start, Q[: n - 1]])
        span = np.abs(Q[:n] - prev).max(axis=1)
        k = np.maximum(1, np.ceil(span / res - 1e-9).astype(int))
        if k.max() <= 1:
            return n
        pair = np.repeat(np.arange(n), k - 1)
        first = np.cumsum(k - 1) - (k - 1)
        frac = (np.arange(len(pair)) - first[pair] + 1) / k[pair]     # 1/k .. (k-1)/k per motion
        between = prev[pair] + frac[:, None] * (Q[:n][pair] - prev[pair])
        hit = self.checker.check(self.tree.fk(between)).in_collision
        self.n_checks += len(between)
        if hit.any():
            n = int(pair[np.flatnonzero(hit)[0]])
        return n

    def move(self, q: np.ndarray, T: np.ndarray, D: float) -> None:
        self.q, self.T = q, T
        self.path.append(q)
        self.dist_path.append(D)
        self._reserve_keys(1)
        self._vkeys[self._n_v] = _int_key(q)
        self._n_v += 1
        if D < self.best:
            self.best = D
            self._escaped(D)

    def is_visited(self, q: np.ndarray) -> bool:
        """Whether posture q (its ``posture_key``) already lies on the trajectory: a compiled
        look-up in the visited keys (the greedy runs keep them there; no set of bytes beside)."""
        return bool(key_visited(self._vkeys, self._n_v, _int_key(q)))

    def _reserve_keys(self, more: int) -> None:
        while self._n_v + more > len(self._vkeys):
            self._vkeys = np.vstack([self._vkeys, np.empty_like(self._vkeys)])

    def descend(self, eps: float) -> int:
        """Greedy steps in one compiled run (:func:`greedy_run`, up to RUN_BATCH) with the
        checker's compiled screening; returns its code: RUN_STOPPED (steps made, look before the
        next), RUN_MINIMUM (the next step is a local minimum), RUN_HANDOVER (finish the next step
        with :meth:`handover`) or RUN_PYTHON (take it with :meth:`greedy`). The trajectory, D,
        the visited set, the best distance and the counts are those of as many :meth:`greedy`
        steps and :meth:`move` calls."""
        if self._screen_inputs is None:
            return RUN_PYTHON
        tree, ob = self.tree, self.objective
        joints, deltas = self._candidates()
        self._reserve_keys(RUN_BATCH)
        q, T = self.q.copy(), self.T.copy()
        res = self.settings.motion_resolution
        code = greedy_run(
            T, q, self._cs, self._qkey, self._smoved, joints, deltas, self.lo, self.hi, tree._const, tree._theta,
            tree._d, tree._revolute, tree.parents, tree._moves, self._need, ob._kind, ob._frame, ob._offset,
            ob._direction, ob._target, ob._weights, self._scratch, self._keep, self._D, self._order, self._Ds,
            self._Tout, self._Tm, self._tabu_keys, self._vkeys, self._n_v, -1.0 if res is None else res, eps,
            self.best, bool(self.open), self.max_steps - self.n_greedy, self._runQ, self._runD, self._info,
            *self._screen_inputs)
        self.n_checks += int(self._info[RUN_CHECKS])
        m = int(self._info[RUN_STEPS])
        if m:
            D = self._runD[:m].tolist()
            self.path.extend(self._runQ[:m].copy())
            self.dist_path.extend(D)
            self._n_v += m
            self.q, self.T = q, T
            self.n_greedy += m
            low = min(D)
            if low < self.best:      # with open events, the run stopped at the first step below it
                self.best = low
                self._escaped(low)
        return code

    def handover(self):
        """The step a compiled run handed over (RUN_HANDOVER), finished with the checker's FCL:
        as :meth:`greedy` returns it."""
        joints, deltas = self._candidates()
        count = int(self._info[RUN_COUNT])
        return self._fused_pick(joints, deltas, self._order[:count], self._Ds[:count], int(self._info[RUN_POS]),
                                int(self._info[RUN_VERDICT]), int(self._info[RUN_AT]))

    def _escaped(self, D: float) -> None:
        still = []
        for ev in self.open:
            if D < ev["distance_before"]:
                ev["distance_after"], ev["helped"] = D, True
            else:
                still.append(ev)
        if len(still) < len(self.open) and not still and self.restore_step:
            self.dq, self.restore_step = self.base_dq, False
        self.open = still

    def close_open(self) -> None:
        """Close events that did not get past their minimum (at the next minimum or the end)."""
        for ev in self.open:
            ev["distance_after"] = min(self.dist_path[ev["path_index"]:])
            ev["helped"] = ev["distance_after"] < ev["distance_before"]
        self.open = []

    def apply(self, agent: str, proposal: Proposal) -> bool:
        """Carry out a proposal; False when it was an abort."""
        event = {"agent": agent, "step": len(self.path) - 1, "distance_before": self.best,
                 "distance_after": self.best, "helped": False, "detail": proposal.detail,
                 "path_index": len(self.path) - 1}
        self.events.append(event)
        if proposal.abort:
            return False
        self.open.append(event)
        if proposal.tabu is not None:
            for q in np.atleast_2d(np.asarray(proposal.tabu, dtype=float)):
                if posture_key(q) not in self.tabu:
                    self.tabu.add(posture_key(q))
                    self._tabu_keys = np.vstack([self._tabu_keys, _int_key(q)])
        if proposal.step is not None:
            self.dq = check_finite_number("proposal.step", proposal.step, low=0.0, low_open=True)
            self.restore_step = self.restore_step or proposal.restore_step
        if proposal.postures is not None and len(proposal.postures):
            Q = self.tree.check_q(proposal.postures, "proposal.postures")
            known = self._free_walk
            if known is not None and known[0] is proposal.postures and known[1] is self.q:
                self.n_checks += known[2]      # first_free_walk found it free from here: counted only
            else:
                Q = Q[: self.free_motion_prefix(Q)]
            if len(Q):
                T = self.tree.fk(Q)
                self._move_along(Q, T, self.objective.distances(T))     # the agent's work: not greedy steps
        return True

    def _move_along(self, Q: np.ndarray, T: np.ndarray, D: np.ndarray) -> None:
        """:meth:`move` to each posture of Q (frames T, D) in turn, the keys in one pass: the
        same trajectory, visited keys, best distance and events."""
        m = len(Q)
        self._reserve_keys(m)
        self._vkeys[self._n_v:self._n_v + m] = _int_key(Q)
        self._n_v += m
        self.path.extend(q.copy() for q in Q)
        Ds = D.tolist()
        self.dist_path.extend(Ds)
        self.q, self.T = self.path[-1], T[-1]
        for d in Ds:
            if d < self.best:
                self.best = d
                self._escaped(d)


class SOOPlanner:
    """The single-objective greedy planner of the paper, with or without interventions.

    Parameters
    ----------
    checker : a collision checker (``kinematics.scene.collision.CollisionChecker``) for the model's
        body in the scene
    settings : PlannerSettings
    policy : a co-operation policy (``kinematics.planning.CooperationPolicy``); None gives
        plain SOO (Fig. 1), which stops at the first local minimum
    """

    def __init__(self, checker: Checker, settings: PlannerSettings = DEFAULT_SETTINGS,
                 policy: Policy | None = None) -> None:
        self.checker = checker
        self.settings = settings
        self.policy = policy

    def solve(self, problem: PlanningProblem, rng: np.random.Generator | None = None) -> PlanResult:
        """Plan one trajectory. A failed plan is a result (its status), not an exception."""
        start = time.perf_counter()
        if rng is None:
            rng = np.random.default_rng(0)
        elif not isinstance(rng, np.random.Generator):
            raise fail("rng", rng, "expected a numpy.random.Generator")
        s = _Search(problem, self.checker, self.settings, rng)
        s.deadline = None if self.settings.max_seconds is None else start + self.settings.max_seconds
        status = self._run(s, problem)
        closest = s.path[int(np.argmin(s.dist_path))]     # an IK start the plan already has
        if status in (PlanStatus.NO_PATH, PlanStatus.BUDGET_SPENT) and not s.reach.within_reach(closest):
            status, s.budget = PlanStatus.OUT_OF_REACH, None     # IK ignoring obstacles cannot reach either
        elif s.budget == "max_interventions" and not len(s.goal_postures()):
            status, s.budget = PlanStatus.NO_PATH, None          # no free posture reaches: more would not help
        s.close_open()
        return self._result(s, status, start)

    def _run(self, s: _Search, problem: PlanningProblem) -> PlanStatus:
        eps = self.settings.eps
        inside = bool(np.all((s.q >= s.lo) & (s.q <= s.hi)))
        if not inside or self.checker.check(s.T[None]).in_collision[0]:
            s.n_checks += 1
            return PlanStatus.INVALID_START
        s.n_checks += 1
        for t in problem.terms:
            if isinstance(t, Reach):
                env = reach_radius(s.model, t.effector, s.active, s.q)
                if env is not None and t.weight * (np.linalg.norm(t.target - env[0]) - env[1]) > eps:
                    return PlanStatus.OUT_OF_REACH
        if self.policy is not None:
            self.policy.begin()
        episode: list[str] = []
        episode_best = math.inf     # the best D when the current episode of minima began
        while True:
            if s.dist_path[-1] <= eps:
                return PlanStatus.REACHED
            if s.n_greedy >= s.max_steps:
                return s.ran_out("max_steps")
            if s.deadline is not None and time.perf_counter() > s.deadline:
                return s.ran_out("max_seconds")
            if episode and s.best < episode_best - self.settings.escape_distance:
                episode = []              # well past the minimum: the next one starts afresh
            run = s.descend(eps)          # compiled steps; the deadline is looked at between runs
            if episode and s.best < episode_best - self.settings.escape_distance:
                episode = []
            if run == RUN_STOPPED:
                continue
            if run != RUN_MINIMUM:        # the next step, in Python
                chosen = s.greedy() if run == RUN_PYTHON else s.handover()
                if chosen is not None and not s.is_visited(chosen[0]):
                    s.move(*chosen)
                    s.n_greedy += 1
                    continue
            # A local minimum (paper Fig. 3): the selected posture is already on the trajectory.
            s.close_open()
            if self.policy is None:
                return PlanStatus.NO_PATH
            if s.n_interventions >= self.settings.max_interventions:
                return s.ran_out("max_interventions")
            if not episode:
                episode_best = s.best
            s.spent = None
            picked = self.policy.choose(s.state(), tuple(episode))
            if picked is None:     # every agent declined: for want of budget, or of a way
                return PlanStatus.NO_PATH if s.spent is None else s.ran_out(s.spent)
            agent, proposal = picked
            s.n_interventions += 1
            episode.append(agent)
            if not s.apply(agent, proposal):
                return PlanStatus.ABORTED

    def _result(self, s: _Search, status: PlanStatus, start: float) -> PlanResult:
        path = s.path_array()
        first = next((t for t in s.objective.terms if isinstance(t, Reach)), None)
        eff = s.model.effector(first.effector if first else s.objective.terms[0].effector)
        tree = s.tree              # only the frames placing the effector: bitwise those of tree.fk
        T = np.empty((len(path), tree.n + 1, 4, 4))
        fk_masked(tree.base, tree._const, tree._theta, tree._d, tree._revolute, tree.parents, path,
                  tree.ancestors[eff.frame], T)
        events = tuple(InterventionEvent(agent=e["agent"], step=e["step"], distance_before=e["distance_before"],
                                         distance_after=e["distance_after"], helped=e["helped"], detail=e["detail"])
                       for e in s.events)
        return PlanResult(status=status, path=path, effector_path=eff.position(T),
                          distances=np.array(s.dist_path), distance=s.dist_path[-1], n_steps=len(path) - 1,
                          n_collision_checks=s.n_checks, interventions=events,
                          seconds=time.perf_counter() - start, budget=s.budget)


def plan(model: ArticulatedModel, checker: Checker, q_start: np.ndarray, terms: Sequence, *,
         active: Sequence[int] | None = None, settings: PlannerSettings = DEFAULT_SETTINGS,
         policy: Policy | None = None, rng: np.random.Generator | None = None) -> PlanResult:
    """One call: ``SOOPlanner(checker, settings, policy).solve(PlanningProblem(...), rng)``."""
    problem = PlanningProblem(model=model, q_start=np.asarray(q_start, dtype=float), terms=tuple(terms),
                              active=None if active is None else tuple(active))
    return SOOPlanner(checker, settings, policy).solve(problem, rng)
