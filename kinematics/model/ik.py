"""Inverse kinematics of one effector of a kinematic tree, with casadi and IPOPT.

The problem is built once per :class:`IKSolver` (on the first solve) and solved many times: the
target, the reference posture and the values of the joints that do not move are parameters of
one ``casadi.nlpsol``. For the active joints q_a within their limits it minimises

    |e|^2 + rho |e|_1 + L^2 (3 - tr(R_t^T R)) + rho L |v|_1 + w |q_a - q_ref|^2

where e = p(q) - target [m]; with ``orientation=True`` also R, the effector frame's rotation, and
R_t its target, with 3 - tr(R_t^T R) = 2 (1 - cos angle) ~ angle^2 and v = sin(angle) * axis the
vector part of R_t^T R; L = ``orientation_scale`` [m/rad], w = ``posture_weight``.

Why the l1 terms: with the squared terms alone the posture term drags the effector off a
reachable target by about w |q_a - q_ref| / |J| (millimetres to centimetres for w = 1e-3), far
above any useful tolerance. The l1 terms are an exact penalty (Nocedal & Wright, *Numerical
Optimization*, 2nd ed., sec. 17.2): once rho exceeds the multipliers of the reach constraint, a
reachable target is hit exactly and the posture term only chooses among the exact solutions,
moving a redundant chain along its self-motion to the configuration nearest q_ref. rho scales
with w so that reaching always comes first; the size of w then barely changes the answer (w = 0
leaves the choice among exact solutions to IPOPT). An unreachable target gets, in effect, the
nearest configuration found. The l1 norms are written smoothly with slack variables
s >= |.| (elementwise), so IPOPT sees a smooth problem.

|v|_1 = |sin(angle)| |axis|_1 vanishes at 180 degrees too, which makes valleys there; an
orientation solve that starts far off therefore first runs with the squared term only and then
polishes with the exact term (see :meth:`IKSolver._attempt`).

IPOPT is a local method: from a poor start it can stall, typically against a joint limit; the
``n_restarts`` setting retries from random configurations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from kinematics.errors import check_finite_array, check_finite_number, check_int, fail, frozen_array, is_int
from kinematics.model.body import Effector
from kinematics.model.mdh import JointKind, KinematicTree

# Weight rho of the exact (l1) penalty [1/m] at the default posture weight; it must exceed the
# multipliers of the reach constraint, ~ posture_weight * |q - q_ref| / sigma_min(J), which is
# ~1e-2 for the default weight (up to ~0.2 near singular postures), so it keeps a margin of 5.
_L1_WEIGHT = 1.0
_DEFAULT_POSTURE_WEIGHT = 1e-3

# Orientation starts closer than this to their target [rad] skip the squared-only first solve
# (see IKSolver._attempt): the 180-degree valleys attracted solves from 2 rad away, not from 1.
_DIRECT_BELOW_RAD = math.pi / 4

# Interior-point methods warm-start poorly: the default monotone barrier (mu_init 0.1) and
# bound_push 1e-2 throw a start that is already at the answer back into the interior (re-solving
# from the solution took ~17 iterations on the mannequin). The adaptive (probing) barrier and a
# small push let a solve from a nearby posture finish in ~5; measured on the Panda, the RRR and
# the mannequin, cold solves cost about the same.
_IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                  "ipopt.mu_strategy": "adaptive", "ipopt.mu_oracle": "probing",
                  "ipopt.bound_push": 1e-4, "ipopt.bound_frac": 1e-4}


# ---------------------------------------------------------------------- symbolic kinematics
# Joint values for the symbolic kinematics: a casadi column or row, or n scalars (casadi or float).
SymbolicQ = ca.SX | ca.MX | ca.DM | Sequence


def _local_sym(tree: KinematicTree, j: int, qj):
    """``C_j Rz(theta_j) Tz(d_j)`` as a casadi 4x4, ``qj`` symbolic (SX or MX) or numeric."""
    joint = tree.joints[j]
    C = ca.DM(tree.arrays.const[j])
    if joint.kind is JointKind.REVOLUTE:
        th, d = joint.theta + qj, joint.d
    else:
        th, d = joint.theta, joint.d + qj
    c, s = ca.cos(th), ca.sin(th)
    # Same algebra as KinematicTree._local: only the first two columns of C mix.
    return ca.horzcat(C[:, 0] * c + C[:, 1] * s, C[:, 1] * c - C[:, 0] * s,
                      C[:, 2], C[:, 2] * d + C[:, 3])


def _check_sym_q(tree: KinematicTree, q):
    if isinstance(q, (ca.SX, ca.MX, ca.DM)):
        if q.shape not in ((tree.n, 1), (1, tree.n)):
            raise fail("q", f"casadi {type(q).__name__} of shape {q.shape}",
                       f"expected {tree.n} entries")
        return [q[j] for j in range(tree.n)]
    q = list(q)
    if len(q) != tree.n:
        raise fail("q", f"sequence of length {len(q)}", f"expected {tree.n} entries")
    return q


def symbolic_frame(tree: KinematicTree, q: SymbolicQ, frame: int) -> ca.SX | ca.MX | ca.DM:
    """World frame ``frame`` as a casadi expression, built along the path from the base only.

    Parameters
    ----------
    tree : KinematicTree
    q : casadi SX/MX/DM of n entries, or a sequence of n scalars (casadi or float) [rad or m]
    frame : int, frame index (0 the base, j + 1 joint j)

    Returns
    -------
    T : casadi (4, 4), same type as the symbolic entries of ``q``
    """
    if not (isinstance(frame, (int, np.integer)) and 0 <= frame <= tree.n):
        raise fail("frame", frame, f"expected a frame index in 0..{tree.n}")
    q = _check_sym_q(tree, q)
    path = []
    j = int(frame) - 1
    while j >= 0:
        path.append(j)
        j = int(tree.parents[j])
    T = ca.DM(tree.base)
    for j in reversed(path):
        T = ca.mtimes(T, _local_sym(tree, j, q[j]))
    return T


def symbolic_fk(tree: KinematicTree, q: SymbolicQ) -> list:
    """All world frames as casadi expressions, the symbolic twin of :meth:`KinematicTree.fk`.

    Parameters
    ----------
    tree : KinematicTree
    q : casadi SX/MX/DM of n entries, or a sequence of n scalars [rad or m]

    Returns
    -------
    T : list of n + 1 casadi (4, 4); ``T[0]`` the base, ``T[j + 1]`` the frame of joint j
    """
    q = _check_sym_q(tree, q)
    T = [ca.DM(tree.base)]
    for j in range(tree.n):
        T.append(ca.mtimes(T[int(tree.parents[j]) + 1], _local_sym(tree, j, q[j])))
    return T


# ---------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class IKResult:
    """The outcome of one IK solve.

    Attributes
    ----------
    q : (n,) float
        Full joint vector [rad or m]: the active joints solved (within their limits), the others
        as given in ``q0``. Never worse than ``q0`` itself: if ``q0`` already reached and the
        solve did not, ``q0`` (clipped into the limits) is returned.
    success : bool
        ``residual <= tol`` (and ``orientation_error <= orientation_tol`` when used) and every
        joint within its limits.
    residual : float
        Distance from the effector to the target at ``q`` [m], by numpy forward kinematics.
    orientation_error : float
        Angle between the effector frame and its target rotation [rad]; NaN without orientation.
    status : str
        IPOPT's return status of the solve that gave ``q`` (e.g. ``"Solve_Succeeded"``).
    iterations : int
        IPOPT iterations, summed over restarts.
    """

    q: np.ndarray
    success: bool
    residual: float
    orientation_error: float
    status: str
    iterations: int


@dataclass(frozen=True, eq=False)
class IKPathResult:
    """The outcome of :meth:`IKSolver.solve_path`, one row per target.

    Attributes
    ----------
    qs : (M, n) float, joint vectors [rad or m]
    success : (M,) bool
    residual : (M,) float [m]
    orientation_error : (M,) float [rad], NaN without orientation
    status : tuple of M str
    iterations : (M,) int
    """

    qs: np.ndarray
    success: np.ndarray
    residual: np.ndarray
    orientation_error: np.ndarray
    status: tuple[str, ...]
    iterations: np.ndarray


# ---------------------------------------------------------------------- solver
class IKSolver:
    """Reach a target with one effector by moving some joints of a tree.

    The constructor only stores settings; the casadi problem is built on the first solve and
    reused by every later one (see :attr:`nlp`).

    Parameters
    ----------
    tree : KinematicTree
    effector : Effector
        The point to place (``frame``, ``offset``); with ``orientation=True`` the rotation of
        its frame is also matched.
    active : sequence of int, optional
        Indices of the joints that move; all joints when omitted. The others keep their values
        from ``q0``.
    orientation : bool
        Whether :meth:`solve` also takes a target rotation for the effector's frame.
    posture_weight : float
        Weight w >= 0 of |q_a - q_ref|^2 [m^2/rad^2]. Reaching comes first; among the
        configurations that reach, it picks the one (locally) nearest ``q_ref`` (see the module
        notes). 0 disables it; tiny values slow convergence along the self-motion.
    orientation_scale : float
        L > 0 [m/rad]: one radian of orientation error costs as much as L metres of position error.
    tol : float
        Position tolerance for ``success`` [m], > 0.
    orientation_tol : float
        Orientation tolerance for ``success`` [rad], > 0.
    max_iter : int
        IPOPT iteration limit per solve, >= 1.
    n_restarts : int
        When a solve fails, retry up to this many times from random in-limit configurations of
        the active joints (drawn with the ``rng`` given to :meth:`solve`); the best result wins.
        Escapes local minima (a joint stuck at a limit), at the cost of more solves.
    """

    def __init__(self, tree: KinematicTree, effector: Effector, *,
                 active: Sequence[int] | None = None, orientation: bool = False,
                 posture_weight: float = _DEFAULT_POSTURE_WEIGHT, orientation_scale: float = 0.1,
                 tol: float = 1e-4, orientation_tol: float = 1e-3, max_iter: int = 200,
                 n_restarts: int = 0) -> None:
        if not isinstance(tree, KinematicTree):
            raise fail("tree", tree, "expected a KinematicTree")
        if not isinstance(effector, Effector):
            raise fail("effector", effector, "expected an Effector")
        if not (isinstance(effector.frame, (int, np.integer)) and 0 <= effector.frame <= tree.n):
            raise fail(f"effector {effector.name!r}.frame", effector.frame,
                       f"expected a frame index in 0..{tree.n}")
        if active is None:
            active = tuple(range(tree.n))
        else:
            try:
                active = tuple(active)
            except TypeError:
                raise fail("active", active, "expected a sequence of joint indices") from None
            for j in active:
                if not (is_int(j) and 0 <= j < tree.n):
                    raise fail("active", list(active), f"expected joint indices in 0..{tree.n - 1}")
            if not active:
                raise fail("active", [], "expected at least one joint index")
            if len(set(active)) != len(active):
                raise fail("active", list(active), "joint indices must be unique")
            active = tuple(sorted(int(j) for j in active))
        if not isinstance(orientation, bool):
            raise fail("orientation", orientation, "expected True or False")
        check_int("max_iter", max_iter, low=1)
        check_int("n_restarts", n_restarts, low=0)
        self.tree = tree
        self.effector = effector
        self.active = active
        self.orientation = orientation
        self.posture_weight = check_finite_number("posture_weight", posture_weight, low=0.0)
        self.orientation_scale = check_finite_number("orientation_scale", orientation_scale,
                                                     low=0.0, low_open=True)
        self.tol = check_finite_number("tol", tol, low=0.0, low_open=True)
        self.orientation_tol = check_finite_number("orientation_tol", orientation_tol,
                                                   low=0.0, low_open=True)
        self.max_iter = int(max_iter)
        self.n_restarts = int(n_restarts)
        active_mask = np.zeros(tree.n, dtype=bool)
        active_mask[list(active)] = True
        self._fixed = tuple(int(j) for j in np.flatnonzero(~active_mask))
        self._nlp = None

    # ------------------------------------------------------------------ the problem
    @property
    def nlp(self) -> ca.Function:
        """The casadi ``nlpsol`` Function, built on first use and the same object thereafter."""
        if self._nlp is None:
            self._build()
        return self._nlp

    def _build(self) -> None:
        tree, k = self.tree, len(self.active)
        qa = ca.SX.sym("q_active", k)
        target = ca.SX.sym("target", 3)
        q_ref = ca.SX.sym("q_ref", k)
        q_fixed = ca.SX.sym("q_fixed", len(self._fixed))
        q = [None] * tree.n
        for i, j in enumerate(self.active):
            q[j] = qa[i]
        for i, j in enumerate(self._fixed):
            q[j] = q_fixed[i]
        T = symbolic_frame(tree, q, self.effector.frame)
        e = ca.mtimes(T[:3, :3], ca.DM(self.effector.offset)) + T[:3, 3] - target
        s_pos = ca.SX.sym("s_pos", 3)
        # rho grows with the posture weight so that reaching always comes first (module notes).
        rho = _L1_WEIGHT * max(1.0, self.posture_weight / _DEFAULT_POSTURE_WEIGHT)
        f = ca.sumsqr(e) + rho * ca.sum1(s_pos) + self.posture_weight * ca.sumsqr(qa - q_ref)
        g = [e - s_pos, -e - s_pos]
        x = [qa, s_pos]
        params = [target, q_ref, q_fixed]
        if self.orientation:
            R_t = ca.SX.sym("R_target", 3, 3)
            M = ca.mtimes(R_t.T, T[:3, :3])
            # sin(angle) * axis: the rotation error's vector part.
            v = 0.5 * ca.vertcat(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
            s_rot = ca.SX.sym("s_rot", 3)
            rot_l1 = ca.SX.sym("rot_l1")  # 0 or 1: see _attempt
            L = self.orientation_scale
            # 3 - tr(R_t^T R) = 2 (1 - cos angle) ~ angle^2.
            f += L ** 2 * (3.0 - ca.trace(M)) + rot_l1 * rho * L * ca.sum1(s_rot)
            g += [v - s_rot, -v - s_rot]
            x.append(s_rot)
            params += [ca.vec(R_t), rot_l1]
        opts = dict(_IPOPT_OPTIONS, **{"ipopt.max_iter": self.max_iter})
        nlp = {"x": ca.vertcat(*x), "p": ca.vertcat(*params), "f": f, "g": ca.vertcat(*g)}
        n_slack = 6 if self.orientation else 3
        lim = tree.qlim[list(self.active)]
        self._lbx = np.r_[lim[:, 0], np.zeros(n_slack)]
        self._ubx = np.r_[lim[:, 1], np.full(n_slack, np.inf)]
        self._nlp = ca.nlpsol("ik", "ipopt", nlp, opts)

    # ------------------------------------------------------------------ checks
    def _check_target(self, field: str, target) -> np.ndarray:
        return check_finite_array(field, target, (3,))

    def _check_q(self, field: str, q) -> np.ndarray:
        return check_finite_array(field, q, (self.tree.n,))

    def _check_rotation(self, field: str, rotation) -> np.ndarray | None:
        if not self.orientation:
            if rotation is not None:
                raise fail(field, "a rotation", "this solver was built with orientation=False; "
                           "pass no rotation or build it with orientation=True")
            return None
        if rotation is None:
            raise fail(field, None, "orientation=True needs a (3, 3) target rotation")
        R = check_finite_array(field, rotation, (3, 3))
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or abs(np.linalg.det(R) - 1.0) > 1e-9:
            raise fail(field, R.round(6).tolist(),
                       "expected a rotation matrix (orthonormal, det 1)")
        return R

    # ------------------------------------------------------------------ solving
    def solve(self, target: np.ndarray, q0: np.ndarray, q_ref: np.ndarray | None = None, *,
              rotation: np.ndarray | None = None,
              rng: np.random.Generator | None = None) -> IKResult:
        """Move the active joints so the effector reaches ``target``.

        Parameters
        ----------
        target : (3,) float
            World position for the effector [m].
        q0 : (n,) float
            Full joint vector [rad or m]: the warm start of the active joints and the held value
            of the others.
        q_ref : (n,) float, optional
            Reference posture [rad or m] (its active entries are used); ``q0`` when omitted, so by
            default the solver moves as little as it can.
        rotation : (3, 3) float, optional
            World rotation of the effector's frame; required with ``orientation=True``, refused
            otherwise.
        rng : numpy.random.Generator, optional
            Draws the restart configurations; required when ``n_restarts > 0``.

        Returns
        -------
        IKResult
            Never raises for an unreachable target: ``success`` is False and ``q`` the nearest
            configuration found.
        """
        target = self._check_target("target", target)
        q0 = self._check_q("q0", q0)
        q_ref = q0 if q_ref is None else self._check_q("q_ref", q_ref)
        R = self._check_rotation("rotation", rotation)
        if self.n_restarts > 0 and not isinstance(rng, np.random.Generator):
            raise fail("rng", rng, f"n_restarts={self.n_restarts} needs a numpy.random.Generator")
        return self._solve(target, q0, q_ref, R, rng)

    def _solve(self, target, q0, q_ref, R, rng) -> IKResult:
        act = list(self.active)
        best = self._attempt(target, q0[act], q0, q_ref, R)
        iterations = best.iterations
        if not best.success and self.n_restarts > 0:
            lim = self.tree.qlim[act]
            for _ in range(self.n_restarts):
                trial = self._attempt(target, rng.uniform(lim[:, 0], lim[:, 1]), q0, q_ref, R)
                iterations += trial.iterations
                if self._score(trial) < self._score(best):
                    best = trial
                if best.success:
                    break
        if not best.success:
            # Never hand back worse than the start: from a start that already reached, IPOPT's
            # first steps off the bounds now and then wander (seen ~1 in 100 on 6-D targets).
            lim = self.tree.qlim[act]
            start = self._full(q0, np.clip(q0[act], lim[:, 0], lim[:, 1]))
            residual, angle = self._errors(start, target, R)
            if self._ok(start, residual, angle, R):
                best = IKResult(frozen_array(start), True, residual, angle, best.status, 0)
        return IKResult(best.q, best.success, best.residual, best.orientation_error,
                        best.status, iterations)

    def _ok(self, q, residual, angle, R) -> bool:
        ok = residual <= self.tol and bool(self.tree.within_limits(q)[0])
        return ok and (R is None or angle <= self.orientation_tol)

    def _score(self, r: IKResult) -> tuple:
        err = math.hypot(r.residual, self.orientation_scale * np.nan_to_num(r.orientation_error))
        return (not r.success, err)

    def _attempt(self, target, qa0, q0, q_ref, R) -> IKResult:
        """One solve from ``qa0`` (two with orientation), without restarts."""
        if R is None:
            qa, status, iterations = self._run(target, qa0, q0, q_ref, None, 0.0)
        else:
            # Every l1 measure of the rotation error we tried (|v|_1, the entries of R_t^T R - I)
            # has valleys at 180-degree errors, and IPOPT slid into them on ~40% of random Panda
            # poses. The squared term has none there but leaves a posture bias, so solve with it
            # first, then polish with the exact term switched on from next to the answer.
            # A start already near the answer (a warm start) goes straight to the polish.
            if self._errors(self._full(q0, qa0), target, R)[1] > _DIRECT_BELOW_RAD:
                qa1, status1, iterations = self._run(target, qa0, q0, q_ref, R, 0.0)
            else:
                qa1, status1, iterations = qa0, "", 0
            qa, status, more = self._run(target, qa1, q0, q_ref, R, 1.0)
            iterations += more
            # From a pose that is still far off, the polish can slide into a 180-degree valley.
            if (iterations > more
                    and self._error(q0, qa, target, R) > self._error(q0, qa1, target, R)):
                qa, status = qa1, status1
        q = self._full(q0, qa)
        residual, angle = self._errors(q, target, R)
        return IKResult(frozen_array(q), self._ok(q, residual, angle, R), residual, angle, status,
                        iterations)

    def _run(self, target, qa0, q0, q_ref, R, rot_l1) -> tuple[np.ndarray, str, int]:
        """One IPOPT solve; returns the active joints (clipped to limits), status, iterations."""
        nlp = self.nlp
        act = list(self.active)
        T0 = self.tree.fk(self._full(q0, qa0))
        # Slacks start feasible (s >= |e|) so IPOPT begins at a consistent point.
        s0 = [np.abs(self.effector.position(T0)[0] - target)]
        params = [target, q_ref[act], q0[list(self._fixed)]]
        if R is not None:
            M = R.T @ T0[0, self.effector.frame, :3, :3]
            s0.append(0.5 * np.abs([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]]))
            params += [R.ravel(order="F"), [rot_l1]]  # casadi's vec is column-major
        out = nlp(x0=np.concatenate([qa0] + s0), p=np.concatenate(params),
                  lbx=self._lbx, ubx=self._ubx, lbg=-np.inf, ubg=0.0)
        stats = nlp.stats()
        # IPOPT may relax bounds by ~1e-8; clip so the returned q is within limits exactly.
        lim = self.tree.qlim[act]
        qa = np.clip(np.asarray(out["x"]).ravel()[:len(act)], lim[:, 0], lim[:, 1])
        return qa, str(stats["return_status"]), int(stats["iter_count"])

    def _full(self, q0, qa) -> np.ndarray:
        q = q0.copy()
        q[list(self.active)] = qa
        return q

    def _error(self, q0, qa, target, R) -> float:
        residual, angle = self._errors(self._full(q0, qa), target, R)
        return math.hypot(residual, self.orientation_scale * angle)

    def _errors(self, q, target, R) -> tuple[float, float]:
        T = self.tree.fk(q)
        residual = float(np.linalg.norm(self.effector.position(T)[0] - target))
        if R is None:
            return residual, math.nan
        M = R.T @ T[0, self.effector.frame, :3, :3]
        sin = 0.5 * math.hypot(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
        return residual, math.atan2(sin, 0.5 * (np.trace(M) - 1.0))

    def solve_path(self, targets: np.ndarray, q0: np.ndarray, *, q_ref: np.ndarray | None = None,
                   rotations: np.ndarray | None = None,
                   rng: np.random.Generator | None = None) -> IKPathResult:
        """Solve a sequence of targets, each warm-started from the previous solution.

        Meant for retargeting motion capture frame by frame: consecutive targets are close, so
        each solve starts next to its answer, and the default reference (the previous solution)
        keeps a redundant arm from drifting along its null space.

        Parameters
        ----------
        targets : (M, 3) float
            World positions [m], M >= 1.
        q0 : (n,) float
            Start of the first solve; the inactive joints keep these values throughout.
        q_ref : (n,) or (M, n) float, optional
            One reference posture for every frame or one per frame (e.g. the captured joint
            angles); the previous solution (``q0`` for the first frame) when omitted.
        rotations : (M, 3, 3) float, optional
            Target rotations, with ``orientation=True`` only.
        rng : numpy.random.Generator, optional
            For restarts, as in :meth:`solve`.

        Returns
        -------
        IKPathResult
        """
        targets = check_finite_array("targets", targets, (None, 3))
        M = targets.shape[0]
        if M == 0:
            raise fail("targets", "array of shape (0, 3)", "expected at least one target")
        q0 = self._check_q("q0", q0)
        n = self.tree.n
        if q_ref is not None:
            q_ref = check_finite_array("q_ref", q_ref)
            if q_ref.shape == (n,):
                q_ref = np.broadcast_to(q_ref, (M, n))
            elif q_ref.shape != (M, n):
                raise fail("q_ref", f"array of shape {q_ref.shape}",
                           f"expected shape ({n},) or ({M}, {n})")
        if self.orientation:
            if rotations is None:
                raise fail("rotations", None,
                           f"orientation=True needs ({M}, 3, 3) target rotations")
            rotations = check_finite_array("rotations", rotations, (M, 3, 3))
            Rs = [self._check_rotation(f"rotations[{m}]", rotations[m]) for m in range(M)]
        else:
            self._check_rotation("rotations", rotations)
            Rs = [None] * M
        if self.n_restarts > 0 and not isinstance(rng, np.random.Generator):
            raise fail("rng", rng, f"n_restarts={self.n_restarts} needs a numpy.random.Generator")

        results = []
        q = q0
        for m in range(M):
            ref = q if q_ref is None else q_ref[m]
            r = self._solve(targets[m], q, ref, Rs[m], rng)
            results.append(r)
            q = np.array(r.q)
        return IKPathResult(
            qs=frozen_array(np.stack([r.q for r in results])),
            success=frozen_array([r.success for r in results]),
            residual=frozen_array([r.residual for r in results]),
            orientation_error=frozen_array([r.orientation_error for r in results]),
            status=tuple(r.status for r in results),
            iterations=frozen_array(np.array([r.iterations for r in results], dtype=int)),
        )
