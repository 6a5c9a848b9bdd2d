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

The same solutions, filtered to the collision-free ones, are the goal postures the complete
agent (``kinematics.planning.connect.ConnectEscape``) grows its goal trees from.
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


class ReachPostures:
    """The inverse-kinematics postures of one plan's reach terms, solved lazily and kept.

    Parameters
    ----------
    model : ArticulatedModel; terms : the plan's Reach / Gaze terms; active : the moving joints
    q_start : (n,) the start posture (the first IK start, and the values of the other joints)
    eps : the plan's stopping threshold [m]
    rng : the plan's Generator; the random IK starts come from a child of it (``spawn``), so
        they are seeded by the plan and leave its own stream alone
    n_starts : IK starts per reach term, the start posture first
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

    def goals(self, free: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """(k, n) collision-free postures that bring the first reach term's effector within
        eps / weight of its target, from all ``n_starts`` starts; ``free`` checks (N, n) postures."""
        if self._goals is None:
            n = len(self.q_start)
            found = np.zeros((0, n))
            if self.reaches:
                while len(self._solved[0]) < self.n_starts:
                    self._solve(0)
                term = self.reaches[0]
                tol = self.eps / term.weight
                Q = np.array([q for q, r in self._solved[0] if r <= tol]).reshape(-1, n)
                if len(Q):
                    Q = np.vstack([Q, self._around(Q, term, tol)])
                    found = Q[free(Q)]
            self._goals = found
        return self._goals
