"""Whether a target lies within reach, and the postures that reach it.

Two tests decide that a reach target lies outside the reach envelope (``PlanStatus.OUT_OF_REACH``):

* before planning, a bound from the chain's lengths (:func:`reach_radius`, below):
  no posture of the active joints brings the effector farther from the first active joint than
  the sum of the distances between successive active joint origins and the effector, so a
  target farther than that (by more than eps / weight) is out of reach whatever the joint
  limits; the test is sound (never says "out of reach" for a reachable target);
* after a plan failed, inverse kinematics ignoring every obstacle, within the joint limits: the
  compiled damped least squares (:func:`batched_ik`) from the start posture, the plan's closest
  posture and GOAL_STARTS - 1 seeded random postures of the active joints (every other one
  aiming at a random point within eps of the target, so the goal postures are not all pressed
  against an obstacle beside it), stopping at the first that brings the effector within
  eps / weight of the target; when none does, IPOPT (``kinematics.model.IKSolver``) from the
  start posture and the least-squares ends nearest the target, REACH_CONFIRM solves in all, and
  when these miss too the target is taken as out of reach. This catches what joint limits
  forbid (a shoulder that does not turn backward). Both are local methods, so this test is
  strong evidence, not a proof. A reachable target costs microseconds (the first start
  usually reaches); IPOPT runs only for targets that are most likely out of reach.

The goal postures the complete agent (``kinematics.planning.connect.ConnectEscape``) grows its
goal trees from, and the sampling escape steers at, come from the same damped least squares
(Levenberg-Marquardt with Sugihara's error-dependent damping) run from all GOAL_STARTS starts
(the reach test's, drawn once per plan), each start in one compiled loop
(:mod:`kinematics.model.ik_kernels`). Any of its solutions within eps / weight also settles
the reach test. The goal candidates differ from the start posture only in the active joints.
Their frames are built in two passes: first only the effector's, in one scratch set, for the
within-eps test (for the postures drawn around the solutions in the same compiled pass that
draws them and tests the limits, :func:`kinematics.model.ik_kernels.perturbed_in_limits`), then,
for the candidates kept, every frame an active joint carries over the start posture's others,
bitwise ``tree.fk``'s: in the planner's masked check each candidate's in a one-row scratch as it
is screened (``ScreeningChecker.check_over``), else all into a scratch array reused by later
plans.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np

from kinematics.model import ArticulatedModel, IKSolver
from kinematics.model.body import to_world
from kinematics.model.fk_kernels import fk_over, frame_over
from kinematics.model.ik_kernels import DLSParams, IKChain, dls_ik, perturbed_in_limits
from kinematics.planning.contracts import Reach

_SOLVERS: OrderedDict = OrderedDict()
_MAX_SOLVERS = 64          # casadi solvers kept between plans (a study's trees x effectors)


def _solver(model: ArticulatedModel, effector: str, active: tuple) -> IKSolver:
    """One IKSolver per (tree, effector, active), built once and reused by later plans."""
    tree = model.tree
    key = (id(tree), effector, active)
    hit = _SOLVERS.get(key)
    if hit is not None and hit[0] is tree:       # the tree is held, so its id is not reused
        _SOLVERS.move_to_end(key)
        return hit[1]
    solver = IKSolver(tree, model.effector(effector), active=active)
    _SOLVERS[key] = (tree, solver)
    while len(_SOLVERS) > _MAX_SOLVERS:
        _SOLVERS.popitem(last=False)
    return solver


DLS_ITERATIONS = 15      # damped least-squares iterations of the goal postures' IK
DLS_BIAS = 1e-3          # Sugihara's bias w_N of the damping [m^2]
DLS_MAX_STEP = 0.3       # the largest joint change of one iteration [rad] (infinity norm)
DLS_STILL = 1e-6         # a start whose step is below this [rad] has stopped
DLS_DONE = 1e-5          # a start this close to its aim [m] is done (eps is centimetres)
GOAL_STARTS = 128        # starts of the goal postures' IK: cheap compiled, so many, to spread
                         # the solutions over the self-motion and find the free ones
REACH_CONFIRM = 4        # IPOPT solves that must all miss before a target is out of reach
_SCRATCH = threading.local()     # the goal candidates' frames: one array per thread, reused by plans


@lru_cache(maxsize=8)
def _spread(per: int) -> np.ndarray:
    """The scales (per,) of the postures drawn around an IK solution, in units of tol."""
    out = np.geomspace(0.25, 4.0, per)
    out.setflags(write=False)
    return out


def _chain(model: ArticulatedModel, effector: str) -> tuple:
    """The compiled IK's view of an effector: its frame, offset, the joints that move it
    (parents first) and the mask of them."""
    tree, eff = model.tree, model.effector(effector)
    moves = np.ascontiguousarray(tree.ancestors[eff.frame])
    return eff.frame, np.ascontiguousarray(eff.offset, dtype=float), np.flatnonzero(moves).astype(np.int64), moves


def batched_ik(model: ArticulatedModel, effector: str, active: tuple, Q0: np.ndarray, aims: np.ndarray,
               iterations: int = DLS_ITERATIONS, target: np.ndarray | None = None,
               tol: float | None = None) -> tuple[np.ndarray, int]:
    """Position IK from many starts: damped least squares within the joint limits, compiled
    (:func:`kinematics.model.ik_kernels.dls_ik`, each start in one compiled loop).

    Each iteration moves every start by dq = (J^T J + (|e|^2 / 2 + w_N) I)^-1 J^T e over the
    active joints (e = aim - effector position), the Levenberg-Marquardt step with Sugihara's
    damping (Sugihara 2011), which stays well-behaved at singular postures and unreachable aims;
    the step is capped at DLS_MAX_STEP and the result clipped into the joint limits.

    Q0 : (K, n) starts; aims : (K, 3) targets [m]. With ``target`` and ``tol``, the starts are
    solved in order up to the first whose result lies within tol of target. Returns the (K, n)
    postures (rows after the stop are the starts) and the index of that first start (K: none,
    or no ``tol`` given).
    """
    tree = model.tree
    act = np.asarray(active, dtype=np.int64)
    frame, offset, chain, moves = _chain(model, effector)
    Q = np.array(Q0, dtype=float)
    first = tol is not None
    aim_at = np.zeros(3) if target is None else np.asarray(target, dtype=float)
    ch = IKChain(act, np.ascontiguousarray(tree.qlim[act, 0]), np.ascontiguousarray(tree.qlim[act, 1]), moves, chain,
                 frame, offset)
    k = dls_ik(Q, np.ascontiguousarray(aims, dtype=float), aim_at, -1.0 if tol is None else float(tol), first, ch,
               tree.arrays, DLSParams(iterations, DLS_BIAS, DLS_MAX_STEP, DLS_STILL, DLS_DONE))
    return Q, k


class ReachPostures:
    """The inverse-kinematics postures of one plan's reach terms, solved lazily and kept.

    Parameters
    ----------
    model : ArticulatedModel; terms : the plan's Reach / Gaze terms; active : the moving joints
    q_start : (n,) the start posture (the first IK start, and the values of the other joints)
    eps : the plan's stopping threshold [m]
    rng : the plan's Generator; the random IK starts come from a child of it (``spawn``), so
        they are seeded by the plan and leave its own stream alone
    n_confirm : IPOPT solves per reach term before the reach test says out of reach (only
        when no least-squares start reached)
    """

    def __init__(self, model: ArticulatedModel, terms: tuple, active: tuple, q_start: np.ndarray,
                 eps: float, rng: np.random.Generator, n_confirm: int = REACH_CONFIRM) -> None:
        self.model, self.active, self.q_start, self.eps = model, tuple(active), q_start, eps
        self.reaches = tuple(t for t in terms if isinstance(t, Reach))
        self._plan_rng, self._rng, self.n_confirm = rng, None, n_confirm
        self._solved: list[list] = [[] for _ in self.reaches]   # per term: (q, residual) that reach
        self._start_sets: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._goals: np.ndarray | None = None
        self._moved: np.ndarray | None = None          # joints an active joint carries (built on use)
        self.n_ipopt = 0                                         # IPOPT solves of the reach test

    def _child(self) -> np.random.Generator:
        if self._rng is None:
            self._rng = self._plan_rng.spawn(1)[0]
        return self._rng

    def _residual(self, term: Reach, Q: np.ndarray) -> np.ndarray:
        tip = self.model.effector(term.effector).position(self.model.tree.fk(Q))
        return np.linalg.norm(tip - term.target, axis=1)

    def within_reach(self, near: np.ndarray | None = None) -> bool:
        """Whether IK ignoring obstacles brings every reach term within eps / weight; True when
        there is no reach term.

        Per term: the compiled damped least squares (:func:`batched_ik`) from the start posture,
        ``near`` (postures the plan already has, e.g. its closest one) and the GOAL_STARTS - 1
        seeded random starts, stopping at the first that reaches; only when none does, IPOPT
        (the real solver, within the limits) from the start posture and the least-squares ends
        nearest the target, ``n_confirm`` solves in all, before the term is taken as out of reach.
        """
        for i, term in enumerate(self.reaches):
            tol = self.eps / term.weight
            if self._solved[i]:
                continue
            # the start posture and the plan's own first: the random starts are drawn only if needed
            first = self.q_start[None] if near is None else np.vstack([self.q_start[None], np.atleast_2d(near)])
            ends = []
            for stage in range(2):
                Q0, aims = (first, np.repeat(term.target[None], len(first), axis=0)) if stage == 0 else self._starts(i)
                Q, k = batched_ik(self.model, term.effector, self.active, Q0, aims, target=term.target, tol=tol)
                if k < len(Q):
                    self._solved[i].append((Q[k], float(self._residual(term, Q[k:k + 1])[0])))
                    break
                ends.append(Q)
            if self._solved[i]:
                continue
            Q = np.vstack(ends)
            nearest = Q[np.argsort(self._residual(term, Q), kind="stable")[:max(self.n_confirm - 1, 0)]]
            if not self._confirm(i, np.vstack([self.q_start[None], nearest])[:self.n_confirm]):
                return False
        return True

    def _confirm(self, i: int, starts: np.ndarray) -> bool:
        """IPOPT toward reach term i's target from each start in turn, up to the first that
        brings the effector within eps / weight (then kept in ``_solved``)."""
        term = self.reaches[i]
        solver = _solver(self.model, term.effector, self.active)
        for q0 in starts:
            self.n_ipopt += 1
            q = solver.solve(term.target, q0, q_ref=q0).q
            r = float(self._residual(term, q[None])[0])
            if r <= self.eps / term.weight:
                self._solved[i].append((q, r))
                return True
        return False

    def _frames_once(self) -> None:
        """What the goal candidates' frames share with the start posture, built on first use:
        the frames an active joint carries (the others are the start's) and the start's frames."""
        if self._moved is None:
            tree = self.model.tree
            self._act = np.asarray(self.active, dtype=np.int64)
            self._moved = np.ascontiguousarray(tree.arrays.moves[list(self.active)].any(axis=0))
            self._T_start = tree.fk(self.q_start)[0]

    def _tip_distances(self, placed: np.ndarray, term: Reach) -> np.ndarray:
        """How far each effector frame (N, 4, 4) puts the effector from the target (the
        arithmetic of ``eff.position`` and :meth:`_residual`, so the same bits)."""
        tip = to_world(placed[:, None], 0, self.model.effector(term.effector).offset)
        return np.linalg.norm(tip - term.target, axis=1)

    def _around(self, Q: np.ndarray, term: Reach, tol: float, per: int = 64) -> np.ndarray:
        """The IK solutions Q followed by seeded random postures around them that still bring the
        effector within tol of the target: the solutions may all touch an obstacle beside it.
        Drawn, limited and their effector frames built in one compiled pass
        (:func:`perturbed_in_limits`), written after Q in one array (no stacking)."""
        tree = self.model.tree
        eff = self.model.effector(term.effector)
        Z = self._child().normal(size=(len(Q) * per, len(self.active)))
        scale = np.tile(tol * _spread(per), len(Q))
        P = np.empty((len(Q) * (per + 1), tree.n))
        P[:len(Q)] = Q
        placed = np.empty((len(Q) * per, 4, 4))
        k = perturbed_in_limits(Q, per, scale, Z, self._act, tree.arrays, self._T_start,
                                np.ascontiguousarray(tree.ancestors[eff.frame] & self._moved), eff.frame,
                                P[len(Q):], placed)
        keep = np.ones(len(Q) + k, dtype=bool)
        keep[len(Q):] = self._tip_distances(placed[:k], term) <= tol
        return P[:len(Q) + k][keep]

    def _near_target(self, P: np.ndarray, term: Reach, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """The postures P (which differ from q_start only in the active joints) whose effector
        lies within tol of the term's target, and their distances to it; only the frames of the
        effector's chain are built."""
        tree = self.model.tree
        eff = self.model.effector(term.effector)
        placed = np.empty((len(P), 4, 4))                        # the effector's frame
        frame_over(self._T_start, tree.arrays, P, np.ascontiguousarray(tree.ancestors[eff.frame] & self._moved),
                   eff.frame, placed)
        r = self._tip_distances(placed, term)
        near = r <= tol
        return P[near], r[near]

    def _frames(self, Q: np.ndarray) -> np.ndarray:
        """The frames (N, n+1, 4, 4) of postures Q that differ from q_start only in the active
        joints: those an active joint carries built, the others copied (bitwise ``tree.fk``'s),
        in this thread's scratch array (valid until the next call)."""
        tree = self.model.tree
        buf = getattr(_SCRATCH, "T", None)
        if buf is None or buf.shape[1] != tree.n + 1 or len(buf) < len(Q):
            buf = _SCRATCH.T = np.empty((max(len(Q), 2 * (0 if buf is None else len(buf))), tree.n + 1, 4, 4))
        T = buf[:len(Q)]
        fk_over(self._T_start, tree.arrays, Q, self._moved, T)
        return T

    def _starts(self, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The IK starts of reach term i (the start posture, then seeded random postures of the
        active joints) and their aims (every other one a random point within eps), drawn once
        per plan: the reach test and the goal postures share them."""
        if i not in self._start_sets:
            act = list(self.active)
            term = self.reaches[i]
            lo, hi = self.model.tree.qlim[act, 0], self.model.tree.qlim[act, 1]
            rng = self._child()
            Q0 = np.repeat(self.q_start[None], GOAL_STARTS, axis=0)
            Q0[1:, act] = rng.uniform(lo, hi, size=(GOAL_STARTS - 1, len(act)))
            u = rng.normal(size=(GOAL_STARTS, 3))
            u *= 0.8 * (self.eps / term.weight) / np.maximum(np.linalg.norm(u, axis=1), 1e-12)[:, None]
            u[::2] = 0.0
            self._start_sets[i] = Q0, term.target + u
        return self._start_sets[i]

    def goals(self, free: Callable[..., np.ndarray], masked: bool = False) -> np.ndarray:
        """(k, n) collision-free postures that bring the first reach term's effector within
        eps / weight of its target, from GOAL_STARTS starts of :func:`batched_ik` and
        seeded postures around them; ``free(Q, T)`` checks (N, n) postures given their frames
        (N, n+1, 4, 4). With ``masked``, ``free(Q, moved=..., base=...)`` gets instead the (n+1,)
        frames an active joint carries and the start posture's frames (the candidates differ
        from it only in the active joints, so their other frames are the start's, bitwise), and
        builds the candidates' frames itself (see ``kinematics.planning.soo._Search.free``).
        Computed once per plan."""
        if self._goals is None:
            n = len(self.q_start)
            found = np.zeros((0, n))
            if self.reaches:
                term = self.reaches[0]
                tol = self.eps / term.weight
                self._frames_once()
                Q0, aims = self._starts()
                # the IK and the postures around its solutions change only the active joints
                Q, r = self._near_target(batched_ik(self.model, term.effector, self.active, Q0, aims)[0], term, tol)
                if len(Q):
                    if not self._solved[0]:                  # reachable: the reach test needs no IPOPT
                        self._solved[0].append((Q[0], float(r[0])))
                    Q = self._around(Q, term, tol, per=16)
                    if masked:                                 # built as they are screened
                        found = Q[free(Q, moved=np.concatenate([[False], self._moved]), base=self._T_start)]
                    else:
                        found = Q[free(Q, self._frames(Q))]     # built once, for the kept only
            self._goals = found
        return self._goals


def reach_radius(model: ArticulatedModel, effector: str, active: Sequence[int],
                 q: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The reach envelope of an effector when only ``active`` joints move.

    Returns (centre (3,), radius) with every reachable effector position inside the ball, or
    None when an active prismatic joint makes the envelope unbounded by this measure. The distance
    between successive active joint origins along the chain is invariant under the revolute
    joints, so the radius is their sum.
    """
    try:
        key = (id(model), effector, tuple(active), np.asarray(q, dtype=float).tobytes())
    except (TypeError, ValueError):
        return _reach_radius(model, effector, active, q)       # raises the InputError naming it
    hit = _ENVELOPES.get(key)
    if hit is not None and hit[0] is model:       # the model is held, so its id is not reused
        return hit[1]
    env = _reach_radius(model, effector, active, q)
    if env is not None:
        env[0].setflags(write=False)              # shared by the calls that ask again
    _ENVELOPES[key] = (model, env)
    while len(_ENVELOPES) > _MAX_ENVELOPES:
        _ENVELOPES.popitem(last=False)
    return env


_ENVELOPES: OrderedDict = OrderedDict()
_MAX_ENVELOPES = 16      # reach_radius answers kept: a plan asks at its start for its budget
                         # and its out-of-reach test, with the same arguments


def _reach_radius(model: ArticulatedModel, effector: str, active: Sequence[int],
                  q: np.ndarray) -> tuple[np.ndarray, float] | None:
    """:func:`reach_radius` computed (the cache's miss)."""
    tree = model.tree
    e = model.effector(effector)
    moving = set(active)
    chain = [j for j in range(tree.n) if tree.ancestors[e.frame, j] and j in moving]
    T = tree.fk(q)[0]
    tip = T[e.frame, :3, :3] @ e.offset + T[e.frame, :3, 3]
    if not chain:
        return tip.copy(), 0.0
    if any(tree.joints[j].kind == "prismatic" for j in chain):
        return None
    points = [T[j + 1, :3, 3] for j in chain] + [tip]
    radius = float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True)))
    return points[0].copy(), radius


def descent_rate(model: ArticulatedModel, terms: Sequence, active: Sequence[int], q: np.ndarray) -> float:
    """How fast D can drop per radian of one joint [m/rad]: the sum over the terms of the weight
    times the lever (a reach: its envelope radius, the effector's largest lever arm; a gaze: 1).
    A reach moved by an active prismatic joint counts 1 m/m. Sizes the step budget."""
    rate = 0.0
    for t in terms:
        if isinstance(t, Reach):
            env = reach_radius(model, t.effector, active, q)
            rate += t.weight * (1.0 if env is None else env[1])
        else:
            rate += t.weight
    return rate
