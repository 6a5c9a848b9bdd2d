"""Whether a target lies within reach, and the postures that reach it.

Two tests decide that a reach target lies outside the reach envelope (``PlanStatus.OUT_OF_REACH``):

* before planning, a bound from the chain's lengths (:func:`kinematics.planning.soo.reach_radius`):
  no posture of the active joints brings the effector farther from the first active joint than
  the sum of the distances between successive active joint origins and the effector, so a
  target farther than that (by more than eps / weight) is out of reach whatever the joint
  limits; the test is sound (never says "out of reach" for a reachable target);
* after a plan failed, inverse kinematics ignoring every obstacle (``kinematics.model.IKSolver``,
  within the joint limits) from the start posture and ``n_starts - 1`` seeded random postures
  of the active joints (every other one aiming at a random point within eps of the target, so
  the goal postures are not all pressed against an obstacle beside it): when none brings the
  effector within eps / weight of the target, the target is taken as out of reach. This
  catches what joint limits forbid (a shoulder that does not turn backward). IPOPT is a local
  method, so this test is strong evidence, not a proof.

The goal postures the complete agent (``kinematics.planning.connect.ConnectEscape``) grows its
goal trees from, and the sampling escape steers at, come from a batched damped least-squares IK
(:func:`batched_ik`, Levenberg-Marquardt with Sugihara's error-dependent damping) run from all
GOAL_STARTS starts at once: one FK and one Jacobian call per iteration for every start, no
Python loop over starts, a hundredth of the cost of as many IPOPT solves. Any of its solutions
within eps / weight also settles the reach test; IPOPT runs only when none is.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from kinematics.model import ArticulatedModel, IKSolver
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
GOAL_STARTS = 128        # starts of the goal postures' IK: cheap batched, so many, to spread
                         # the solutions over the self-motion and find the free ones


def batched_ik(model: ArticulatedModel, effector: str, active: tuple, Q0: np.ndarray, aims: np.ndarray,
               iterations: int = DLS_ITERATIONS) -> np.ndarray:
    """Position IK from many starts at once: damped least squares within the joint limits.

    Each iteration moves every start by dq = (J^T J + (|e|^2 / 2 + w_N) I)^-1 J^T e over the
    active joints (e = aim - effector position), the Levenberg-Marquardt step with Sugihara's
    damping (Sugihara 2011), which stays well-behaved at singular postures and unreachable aims;
    the step is capped at DLS_MAX_STEP and the result clipped into the joint limits.

    Q0 : (K, n) starts; aims : (K, 3) targets [m]. Returns (K, n) postures.
    """
    tree, eff = model.tree, model.effector(effector)
    act = np.asarray(active)
    lo, hi = tree.qlim[act, 0], tree.qlim[act, 1]
    Q = np.array(Q0, dtype=float)
    eye = np.eye(len(act))
    live = np.arange(len(Q))                 # starts still moving
    for _ in range(iterations):
        if not len(live):
            break
        T = tree.fk(Q[live])
        e = aims[live] - eff.position(T)
        J = tree.jacobian(Q[live], eff.frame, eff.offset, T)[:, :, act]     # (K, 3, a)
        damping = 0.5 * np.einsum("ki,ki->k", e, e) + DLS_BIAS
        A = np.einsum("kia,kib->kab", J, J) + damping[:, None, None] * eye
        dq = np.linalg.solve(A, np.einsum("kia,ki->ka", J, e)[..., None])[..., 0]
        span = np.abs(dq).max(axis=1)
        dq *= np.minimum(1.0, DLS_MAX_STEP / np.maximum(span, 1e-12))[:, None]
        Q[live[:, None], act] = np.clip(Q[live][:, act] + dq, lo, hi)
        live = live[(span > DLS_STILL) & (np.linalg.norm(e, axis=1) > DLS_DONE)]
    return Q


class ReachPostures:
    """The inverse-kinematics postures of one plan's reach terms, solved lazily and kept.

    Parameters
    ----------
    model : ArticulatedModel; terms : the plan's Reach / Gaze terms; active : the moving joints
    q_start : (n,) the start posture (the first IK start, and the values of the other joints)
    eps : the plan's stopping threshold [m]
    rng : the plan's Generator; the random IK starts come from a child of it (``spawn``), so
        they are seeded by the plan and leave its own stream alone
    n_starts : IPOPT starts of the reach test per reach term, the start posture first
    """

    def __init__(self, model: ArticulatedModel, terms: tuple, active: tuple, q_start: np.ndarray,
                 eps: float, rng: np.random.Generator, n_starts: int = 32) -> None:
        self.model, self.active, self.q_start, self.eps = model, tuple(active), q_start, eps
        self.reaches = tuple(t for t in terms if isinstance(t, Reach))
        self._plan_rng, self._rng, self.n_starts = rng, None, n_starts
        self._solved: list[list] = [[] for _ in self.reaches]   # per term: (q, residual) so far
        self._goals: np.ndarray | None = None

    def _solve(self, i: int) -> tuple[np.ndarray, float]:
        """One more IK solve of reach term i; the first starts at the start posture."""
        term, done = self.reaches[i], self._solved[i]
        act = list(self.active)
        q0 = self.q_start.copy()
        if done:
            lo, hi = self.model.tree.qlim[act, 0], self.model.tree.qlim[act, 1]
            if self._rng is None:
                self._rng = self._plan_rng.spawn(1)[0]
            q0[act] = self._rng.uniform(lo, hi)
        aim = term.target
        if len(done) % 2:      # every other start aims anywhere within eps: the exact target may be walled in
            u = self._rng.normal(size=3)
            aim = aim + 0.8 * (self.eps / term.weight) * u / max(float(np.linalg.norm(u)), 1e-12)
        result = _solver(self.model, term.effector, self.active).solve(aim, q0, q_ref=q0)
        tip = self.model.effector(term.effector).position(self.model.tree.fk(result.q))[0]
        done.append((result.q, float(np.linalg.norm(tip - term.target))))
        return done[-1]

    def within_reach(self) -> bool:
        """Whether IK ignoring obstacles brings every reach term within eps / weight (stops at
        the first start that does); True when there is no reach term."""
        for i, term in enumerate(self.reaches):
            tol = self.eps / term.weight
            if any(r <= tol for _, r in self._solved[i]):
                continue
            while len(self._solved[i]) < self.n_starts:
                if self._solve(i)[1] <= tol:
                    break
            else:
                return False
        return True

    def _around(self, Q: np.ndarray, term: Reach, tol: float, per: int = 64) -> np.ndarray:
        """Seeded random postures around the IK solutions Q that still bring the effector within
        tol of the target (one batched FK): the solutions may all touch an obstacle beside it."""
        act = list(self.active)
        tree = self.model.tree
        if self._rng is None:
            self._rng = self._plan_rng.spawn(1)[0]
        P = np.repeat(Q, per, axis=0)
        scale = tol * np.geomspace(0.25, 4.0, per)[np.tile(np.arange(per), len(Q))]
        P[:, act] += scale[:, None] * self._rng.normal(size=(len(P), len(act)))
        P = P[tree.within_limits(P)]
        tip = self.model.effector(term.effector).position(tree.fk(P))
        return P[np.linalg.norm(tip - term.target, axis=1) <= tol]

    def _starts(self) -> tuple[np.ndarray, np.ndarray]:
        """The IK starts of the first reach term (the start posture, then seeded random postures
        of the active joints) and their aims (every other one a random point within eps)."""
        act = list(self.active)
        term = self.reaches[0]
        lo, hi = self.model.tree.qlim[act, 0], self.model.tree.qlim[act, 1]
        if self._rng is None:
            self._rng = self._plan_rng.spawn(1)[0]
        Q0 = np.repeat(self.q_start[None], GOAL_STARTS, axis=0)
        Q0[1:, act] = self._rng.uniform(lo, hi, size=(GOAL_STARTS - 1, len(act)))
        u = self._rng.normal(size=(GOAL_STARTS, 3))
        u *= 0.8 * (self.eps / term.weight) / np.maximum(np.linalg.norm(u, axis=1), 1e-12)[:, None]
        u[::2] = 0.0
        return Q0, term.target + u

    def goals(self, free: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """(k, n) collision-free postures that bring the first reach term's effector within
        eps / weight of its target, from GOAL_STARTS starts of :func:`batched_ik` and
        seeded postures around them; ``free`` checks (N, n) postures. Computed once per plan."""
        if self._goals is None:
            n = len(self.q_start)
            found = np.zeros((0, n))
            if self.reaches:
                term = self.reaches[0]
                tol = self.eps / term.weight
                Q0, aims = self._starts()
                Q = batched_ik(self.model, term.effector, self.active, Q0, aims)
                tip = self.model.effector(term.effector).position(self.model.tree.fk(Q))
                Q = Q[np.linalg.norm(tip - term.target, axis=1) <= tol]
                if len(Q):
                    self._solved[0].append((Q[0], 0.0))      # reachable: the reach test needs no IPOPT
                    Q = np.vstack([Q, self._around(Q, term, tol, per=16)])
                    found = Q[free(Q)]
            self._goals = found
        return self._goals
