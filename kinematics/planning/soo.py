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
checker), a :class:`kinematics.planning.contracts.ScreeningChecker` (checked once, when the
planner is built): its compiled screening (``screen_arrays``) judges every candidate, the
checker's FCL only what the screening leaves. Nothing is rebuilt per step. The greedy steps
between two local minima run in compiled runs (:mod:`kinematics.planning.greedy_kernels`): D of every
candidate from only the frames the terms read, then each candidate's frames built and screened
in order of D (only the pairs with a shape the step moves) until one is not proven in collision,
and the motion to it; a step the screening cannot decide is handed back to Python, where the
checker's FCL judges only the pairs the screening leaves.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from kinematics.errors import check_finite_number, fail, is_int
from kinematics.model import ArticulatedModel, KinematicTree
from kinematics.model.fk_kernels import fk_batch, fk_masked, fk_over
from kinematics.planning.blocking import blocking_pair, start_pair
from kinematics.planning.contracts import (
    DEFAULT_SETTINGS,
    InterventionEvent,
    PlannerSettings,
    PlannerState,
    PlanningProblem,
    PlanResult,
    PlanStatus,
    Policy,
    Proposal,
    Reach,
    ScreeningChecker,
    check_screening,
)
from kinematics.planning.greedy_kernels import (
    RUN_AT,
    RUN_CHECKS,
    RUN_COUNT,
    RUN_INFO,
    RUN_MINIMUM,
    RUN_POS,
    RUN_STEPS,
    RUN_STOPPED,
    RUN_VERDICT,
    RunLimits,
    SearchState,
    greedy_run,
    int_key,
    key_visited,
    shapes_moved,
)
from kinematics.planning.kernels import (
    candidate_buffers,
    screen_in_order,
    screen_motion,
)
from kinematics.planning.objective import Objective
from kinematics.planning.prefix_kernels import motion_steps, scan_postures
from kinematics.planning.reach import ReachPostures, descent_rate, reach_radius
from kinematics.planning.walk_kernels import WalkTries, first_free_walk, walk
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT

RUN_BATCH = 64     # greedy steps per compiled run at most (the deadline is looked at between runs)


def _shapes_moved(tree: KinematicTree, shape_i: np.ndarray) -> np.ndarray:
    """``shapes_moved`` of a tree and a checker's packed shapes (shared per body), kept by the
    tree per body's shapes: every plan of a member in every design asks it. Never written to."""
    held = tree.derived(("planning.shapes_moved",), dict)     # id(shape_i) -> (shape_i, moved)
    got = held.get(id(shape_i))
    if got is None or got[0] is not shape_i:
        got = held[id(shape_i)] = (shape_i, shapes_moved(tree.arrays.moves, shape_i))
    return got[1]


class _Search:
    """The mutable state of one planning run."""

    def __init__(self, problem: PlanningProblem, checker: ScreeningChecker, settings: PlannerSettings,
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
        self.arrays, self.ob, self.sc = self.tree.arrays, self.objective.arrays, checker.screen_arrays
        self.dq = self.base_dq = settings.step
        self.T = self.tree.fk(self.q[None])[0]
        self.path = [self.q.copy()]
        self._path_rows = np.zeros((0, n))        # np.array(self.path) as of the last state()
        self.dist_path = [float(self.objective.distances(self.T[None])[0])]
        self._cands: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        # the compiled search's arrays, built once: the visited keys in order (vkeys[:n_v]), the
        # tabu keys, the candidates' scratch and a run's output
        self.ss = SearchState(cand=candidate_buffers(n), cs=np.empty((n, 3)), qkey=np.empty(n, dtype=np.int64),
                              smoved=_shapes_moved(self.tree, self.sc.shape_i), Tout=np.empty((1, n + 1, 4, 4)),
                              Tm=np.empty((1, n + 1, 4, 4)), tabu=np.zeros((0, n), dtype=np.int64),
                              vkeys=np.empty((256, n), dtype=np.int64), Qout=np.empty((RUN_BATCH, n)),
                              Dout=np.empty(RUN_BATCH), info=np.zeros(RUN_INFO, dtype=np.int64))
        self.ss.vkeys[0] = int_key(self.q)
        self._n_v = 1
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
        self.inside_start = True         # the start within the joint limits (_run sets it)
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
        others are bitwise the start's (the goal postures); the checker then
        screens only the pairs with a shape on those frames (``check_moved``), the others free as
        at the start (which is checked once). ``base`` (n+1, 4, 4), instead of T: the start's
        frames, the postures' being these with the ``moved`` ones built (``check_over``: each
        posture's built and screened in turn, never all written out). The same verdicts and
        checks counted either way."""
        inside = np.all((Q >= self.lo) & (Q <= self.hi), axis=1)
        out = np.zeros(len(Q), dtype=bool)
        if inside.any():
            if base is not None and T is None:
                rows = np.ascontiguousarray(Q if inside.all() else Q[inside])     # the goals: all inside
                if moved is not None and self._start_free():
                    self.n_checks += len(rows)
                    out[inside] = ~self.checker.check_over(self.tree, base, rows, moved).in_collision
                    return out
                T = np.empty((len(rows), self.tree.n + 1, 4, 4))
                fk_over(base, self.arrays, rows, np.ascontiguousarray(moved[1:]), T)
            elif T is None:      # rows within the limits are finite: only the layout is checked
                rows = Q[inside]
                T = (fk_batch(self.arrays, rows)
                     if rows.dtype == np.float64 and rows.ndim == 2 and rows.shape[1] == self.tree.n
                     else self.tree.fk(rows))
            elif not inside.all():
                T = T[inside]
            if moved is not None and self._start_free():
                report = self.checker.check_moved(T, moved)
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

    # ---- the greedy step's hand-over (the step itself: greedy_kernels.greedy_run)
    def _fused_pick(self, joints: np.ndarray, deltas: np.ndarray, order: np.ndarray, D: np.ndarray,
                    pos: int = -1, verdict: int = 0, at: int = 0):
        """The greedy pick with each candidate built and screened in one compiled loop, FCL only
        for the rows the screening leaves, then the motion to a free one checked.
        ``pos, verdict``: the answer of the screening from ``at`` when a compiled call gave it."""
        Tout = self.ss.Tout
        while at < len(order):
            if pos < 0:
                pos, verdict = screen_in_order(self.T, self.q, joints, deltas, order, at, self.arrays, Tout, self.sc)
            self.n_checks += min(pos + 1, len(order)) - at
            if pos == len(order):
                return None
            if verdict == NON_FINITE:
                self.checker.check(Tout)                    # raises the checker's InputError
            k = order[pos]
            if ((verdict == 0 or not self.checker.fcl_rows_collide(verdict))
                    and self._motion_free(joints[k], deltas[k])):
                q = self.q.copy()
                q[joints[k]] += deltas[k]
                return q, Tout[0].copy(), float(D[pos])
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
        self.n_checks += k - 1                         # compiled: FCL only for what screening leaves
        at, Tm = 0, self.ss.Tm
        while True:
            i, v = screen_motion(self.T, self.q, joint, between, at, self.arrays, Tm, self.sc)
            if i == len(between):
                return True
            if v == NON_FINITE:
                self.checker.check(Tm)                 # raises the checker's InputError
            if v == PROVEN_HIT or self.checker.fcl_rows_collide(v):
                return False
            at = i + 1

    def first_free_walk(self, U: np.ndarray, q: np.ndarray, act: np.ndarray, magnitude: float,
                        dq: float) -> tuple[int, np.ndarray | None] | None:
        """The posture perturbation's tries in one compiled loop
        (:func:`kinematics.planning.walk_kernels.walk_tries`): the first row of U whose walk is
        free and ends off the trajectory and that walk, (-1, None) if none. Checks counted as
        :meth:`free_motion_prefix` counts them; :meth:`apply` counts the walk's again but does
        not check it again."""
        res = self.settings.motion_resolution
        wt = WalkTries(act, self.lo[act], self.hi[act], magnitude, dq, -1.0 if res is None else res)
        found, checks, own = first_free_walk(U, q, wt, self.arrays, self.ss.Tm, self.ss.vkeys[:self._n_v],
                                             self.checker)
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
        motion up to the first posture that is not free; they are checked in order only up to
        the first that is blocked (:func:`scan_postures`).
        """
        start = self.q if start is None else start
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
        i, j, pending = 0, 0, -1
        steps = np.ones(len(Q), dtype=np.int64) if k is None else k
        Tm = self.ss.Tm
        while True:
            i, j, v = scan_postures(Q, q0, steps, self.arrays, Tm, k is not None, i, j, pending, self.sc)
            if v == 0 or v == PROVEN_HIT:
                return i
            if v == NON_FINITE:
                self.checker.check(Tm)                # raises the checker's InputError
            pending = int(self.checker.fcl_rows_collide(v))

    def move(self, q: np.ndarray, T: np.ndarray, D: float) -> None:
        self.q, self.T = q, T
        self.path.append(q)
        self.dist_path.append(D)
        self._reserve_keys(1)
        self.ss.vkeys[self._n_v] = int_key(q)
        self._n_v += 1
        if D < self.best:
            self.best = D
            self._escaped(D)

    def is_visited(self, q: np.ndarray) -> bool:
        """Whether posture q (its ``posture_key``) already lies on the trajectory: a compiled
        look-up in the visited keys (the greedy runs keep them there; no set of bytes beside)."""
        return bool(key_visited(self.ss.vkeys, self._n_v, int_key(q)))

    def _reserve_keys(self, more: int) -> None:
        while self._n_v + more > len(self.ss.vkeys):
            self.ss = self.ss._replace(vkeys=np.vstack([self.ss.vkeys, np.empty_like(self.ss.vkeys)]))

    def descend(self, eps: float) -> int:
        """Greedy steps in one compiled run (:func:`greedy_run`, up to RUN_BATCH); returns its
        code: RUN_STOPPED (steps made, look before the next), RUN_MINIMUM (the next step is a
        local minimum) or RUN_HANDOVER (finish the next step with :meth:`handover`). The
        trajectory, D, the visited set, the best distance and the counts are those of as many
        greedy steps and :meth:`move` calls."""
        joints, deltas = self._candidates()
        self._reserve_keys(RUN_BATCH)
        q, T = self.q.copy(), self.T.copy()
        res = self.settings.motion_resolution
        lim = RunLimits(self._n_v, -1.0 if res is None else res, eps, self.best, bool(self.open),
                        self.max_steps - self.n_greedy)
        ss = self.ss
        code = greedy_run(T, q, joints, deltas, self.arrays, self.ob, self.sc, ss, lim)
        self.n_checks += int(ss.info[RUN_CHECKS])
        m = int(ss.info[RUN_STEPS])
        if m:
            D = ss.Dout[:m].tolist()
            self.path.extend(ss.Qout[:m].copy())
            self.dist_path.extend(D)
            self._n_v += m
            self.q, self.T = q, T
            self.n_greedy += m
            low = min((d for d in D if d == d), default=math.inf)     # a NaN D is never a best
            if low < self.best:      # with open events, the run stopped at the first step below it
                self.best = low
                self._escaped(low)
        return code

    def handover(self):
        """The step a compiled run handed over (RUN_HANDOVER), finished with the checker's FCL:
        the selected candidate as (q, frames, D), or None when no candidate is free."""
        joints, deltas = self._candidates()
        info, buf = self.ss.info, self.ss.cand
        count = int(info[RUN_COUNT])
        return self._fused_pick(joints, deltas, buf.order[:count], buf.D_sorted[:count], int(info[RUN_POS]),
                                int(info[RUN_VERDICT]), int(info[RUN_AT]))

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
                key, tabu = int_key(q), self.ss.tabu
                if not key_visited(tabu, len(tabu), key):
                    self.ss = self.ss._replace(tabu=np.vstack([tabu, key]))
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
        for i in range(m):
            self.ss.vkeys[self._n_v + i] = int_key(Q[i])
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
    checker : a collision checker with compiled screening (a
        :class:`kinematics.planning.contracts.ScreeningChecker`, e.g.
        ``kinematics.scene.CollisionChecker``) for the model's body in the scene; InputError for
        one that is not
    settings : PlannerSettings
    policy : a co-operation policy (``kinematics.planning.CooperationPolicy``); None gives
        plain SOO (Fig. 1), which stops at the first local minimum
    """

    def __init__(self, checker: ScreeningChecker, settings: PlannerSettings = DEFAULT_SETTINGS,
                 policy: Policy | None = None) -> None:
        self.checker = check_screening(checker)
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
        collision = None
        if status is PlanStatus.INVALID_START and s.inside_start:
            collision = start_pair(s.model, self.checker, s.path[0])
        elif status is PlanStatus.NO_PATH:
            collision = blocking_pair(s.model, self.checker, s.objective.terms, closest, s.active, s.base_dq)
        return self._result(s, status, start, collision)

    def _run(self, s: _Search, problem: PlanningProblem) -> PlanStatus:
        eps = self.settings.eps
        inside = s.inside_start = bool(np.all((s.q >= s.lo) & (s.q <= s.hi)))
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
            if run != RUN_MINIMUM:        # the step handed over, finished with FCL
                chosen = s.handover()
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

    def _result(self, s: _Search, status: PlanStatus, start: float, collision: tuple | None) -> PlanResult:
        path = s.path_array()
        first = next((t for t in s.objective.terms if isinstance(t, Reach)), None)
        eff = s.model.effector(first.effector if first else s.objective.terms[0].effector)
        tree = s.tree              # only the frames placing the effector: bitwise those of tree.fk
        T = np.empty((len(path), tree.n + 1, 4, 4))
        fk_masked(tree.arrays, path, tree.ancestors[eff.frame], T)
        events = tuple(InterventionEvent(agent=e["agent"], step=e["step"], distance_before=e["distance_before"],
                                         distance_after=e["distance_after"], helped=e["helped"], detail=e["detail"])
                       for e in s.events)
        return PlanResult(status=status, path=path, effector_path=eff.position(T),
                          distances=np.array(s.dist_path), distance=s.dist_path[-1], n_steps=len(path) - 1,
                          n_collision_checks=s.n_checks, interventions=events,
                          seconds=time.perf_counter() - start, budget=s.budget, collision=collision)


def plan(model: ArticulatedModel, checker: ScreeningChecker, q_start: np.ndarray, terms: Sequence, *,
         active: Sequence[int] | None = None, settings: PlannerSettings = DEFAULT_SETTINGS,
         policy: Policy | None = None, rng: np.random.Generator | None = None) -> PlanResult:
    """One call: ``SOOPlanner(checker, settings, policy).solve(PlanningProblem(...), rng)``."""
    problem = PlanningProblem(model=model, q_start=np.asarray(q_start, dtype=float), terms=tuple(terms),
                              active=None if active is None else tuple(active))
    return SOOPlanner(checker, settings, policy).solve(problem, rng)
