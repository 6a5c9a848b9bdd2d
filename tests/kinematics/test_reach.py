"""The reach test and the goal postures' IK (kinematics.planning.reach): the compiled damped
least squares against a plain numpy Levenberg-Marquardt, and the out-of-reach test deciding with
few IPOPT solves (counted on the real solver)."""

import numpy as np
import pytest

from kinematics import planar_robot
from kinematics.model import Anthropometry, IKSolver, mannequin
from kinematics.planning import PlannerSettings, PlanStatus, Reach, plan
from kinematics.planning.reach import (
    DLS_BIAS,
    DLS_DONE,
    DLS_ITERATIONS,
    DLS_MAX_STEP,
    DLS_STILL,
    REACH_CONFIRM,
    ReachPostures,
    batched_ik,
)
from kinematics.scene import CollisionChecker, Scene

MAN = mannequin(Anthropometry(1.755, 84.6, "male"))
ROBOT = planar_robot((0.2, 0.1, 0.2))
LIMITED = planar_robot((0.2, 0.1, 0.2), qlim=(-0.3, 0.3))
BEHIND = np.array([-0.4, 0.0, 0.0])          # within the 0.5 m chain, not within +-0.3 rad joints


def plain_lm(model, effector, active, Q0, aims, iterations=DLS_ITERATIONS):
    """Levenberg-Marquardt with Sugihara's damping in numpy, the (a, a) normal equations."""
    tree, eff = model.tree, model.effector(effector)
    act = np.asarray(active)
    lo, hi = tree.qlim[act, 0], tree.qlim[act, 1]
    Q = np.array(Q0, dtype=float)
    live = np.arange(len(Q))
    for _ in range(iterations):
        if not len(live):
            break
        T = tree.fk(Q[live])
        e = aims[live] - eff.position(T)
        J = tree.jacobian(Q[live], eff.frame, eff.offset, T)[:, :, act]
        damping = 0.5 * np.einsum("ki,ki->k", e, e) + DLS_BIAS
        A = np.einsum("kia,kib->kab", J, J) + damping[:, None, None] * np.eye(len(act))
        dq = np.linalg.solve(A, np.einsum("kia,ki->ka", J, e)[..., None])[..., 0]
        span = np.abs(dq).max(axis=1)
        dq *= np.minimum(1.0, DLS_MAX_STEP / np.maximum(span, 1e-12))[:, None]
        Q[live[:, None], act] = np.clip(Q[live][:, act] + dq, lo, hi)
        live = live[(span > DLS_STILL) & (np.linalg.norm(e, axis=1) > DLS_DONE)]
    return Q


def random_starts(model, active, q0, k, seed):
    rng = np.random.default_rng(seed)
    act = list(active)
    Q0 = np.repeat(q0[None], k, axis=0)
    Q0[:, act] = rng.uniform(model.tree.qlim[act, 0], model.tree.qlim[act, 1], size=(k, len(act)))
    return Q0


@pytest.mark.parametrize("active", [tuple(range(MAN.tree.n)), MAN.joints(["spine", "right_arm"])])
def test_compiled_least_squares_equals_the_plain_levenberg_marquardt(active):
    Q0 = random_starts(MAN, active, MAN.q_home, 64, seed=3)
    aims = np.array([0.5, -0.3, 1.1]) + np.random.default_rng(4).normal(scale=0.2, size=(64, 3))
    Q, k = batched_ik(MAN, "right_hand", active, Q0, aims)
    assert k == len(Q0)
    ref = plain_lm(MAN, "right_hand", active, Q0, aims)
    assert np.abs(Q - ref).max() < 1e-10
    still = np.setdiff1d(np.arange(MAN.tree.n), active)
    assert np.array_equal(Q[:, still], Q0[:, still])             # the other joints are held
    assert MAN.tree.within_limits(Q).all()


def test_least_squares_stops_at_the_first_start_that_reaches():
    active = tuple(range(MAN.tree.n))
    target = np.array([0.45, -0.35, 1.0])
    Q0 = random_starts(MAN, active, MAN.q_home, 40, seed=5)
    aims = np.repeat(target[None], 40, axis=0)
    aims[:3] = [3.0, 0.0, 1.0]                    # these aim out of reach, so they miss the target
    full, _ = batched_ik(MAN, "right_hand", active, Q0, aims)
    err = np.linalg.norm(MAN.effector("right_hand").position(MAN.fk(full)) - target, axis=1)
    first = int(np.flatnonzero(err <= 0.005)[0])
    assert first > 0
    Q, k = batched_ik(MAN, "right_hand", active, Q0, aims, target=target, tol=0.005)
    assert k == first
    assert np.array_equal(Q[:k + 1], full[:k + 1]) and np.array_equal(Q[k + 1:], Q0[k + 1:])
    _, none = batched_ik(MAN, "right_hand", active, Q0[:first], aims[:first], target=target, tol=0.005)
    assert none == first                         # none of the others reached: all solved


@pytest.fixture
def ipopt_solves(monkeypatch):
    """Counts the real IPOPT solver's solves (the call goes through to it)."""
    calls = []
    solve = IKSolver.solve

    def counted(self, *args, **kwargs):
        calls.append(1)
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(IKSolver, "solve", counted)
    return calls


def blocked_scene():
    return Scene("wall").add_box("wall", (0.02, 0.6, 0.1), pose=np.array(
        [[1, 0, 0, 0.3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))


def test_a_reachable_target_behind_a_wall_is_no_path_without_ipopt(ipopt_solves):
    checker = CollisionChecker(blocked_scene(), ROBOT.body)
    r = plan(ROBOT, checker, np.zeros(3) + [1.2, 0, 0], [Reach("tip", [0.4, 0.0, 0.0])],
             settings=PlannerSettings(step=0.05, eps=0.01))
    assert r.status is PlanStatus.NO_PATH
    assert ipopt_solves == []


def test_a_target_the_joint_limits_forbid_is_out_of_reach_after_few_ipopt_solves(ipopt_solves):
    r = plan(LIMITED, CollisionChecker(Scene(), LIMITED.body), np.zeros(3), [Reach("tip", BEHIND)],
             settings=PlannerSettings(step=0.05, eps=0.01))
    assert r.status is PlanStatus.OUT_OF_REACH and r.budget is None
    assert len(ipopt_solves) == REACH_CONFIRM
    # the same target with the joints free is within reach: no IPOPT either
    ipopt_solves.clear()
    reach = ReachPostures(ROBOT, (Reach("tip", BEHIND),), (0, 1, 2), np.zeros(3), 0.01,
                          np.random.default_rng(0))
    assert reach.within_reach() and reach.n_ipopt == 0 and ipopt_solves == []


def test_ipopt_settles_a_target_the_least_squares_missed():
    reach = ReachPostures(ROBOT, (Reach("tip", BEHIND),), (0, 1, 2), np.zeros(3), 0.01,
                          np.random.default_rng(0))
    stretched = np.zeros((1, 3))                     # pointing away: IPOPT stays stuck there
    assert not reach._confirm(0, stretched) and reach.n_ipopt == 1
    assert reach._confirm(0, np.array([[0.0, 0.0, 0.0], [2.0, 0.5, 0.5]]))     # the second reaches
    assert reach.n_ipopt == 3 and reach.within_reach() and reach.n_ipopt == 3
    limited = ReachPostures(LIMITED, (Reach("tip", BEHIND),), (0, 1, 2), np.zeros(3), 0.01,
                            np.random.default_rng(0))
    assert not limited.within_reach() and limited.n_ipopt == REACH_CONFIRM
