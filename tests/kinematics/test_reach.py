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


def test_masked_fk_in_two_passes_is_bitwise_the_full_fk():
    from kinematics.model.fk_kernels import fk_masked
    tree = MAN.tree
    Q = random_starts(MAN, tuple(range(tree.n)), MAN.q_home, 50, seed=2)
    carry = tree.ancestors[MAN.effector("right_hand").frame]
    args = (tree.arrays, Q)
    T = np.full((len(Q), tree.n + 1, 4, 4), np.nan)
    fk_masked(*args, carry, T)
    frames = 1 + np.flatnonzero(carry)
    assert np.array_equal(T[:, frames], tree.fk(Q)[:, frames]) and np.isnan(T[:, 1 + np.flatnonzero(~carry)]).all()
    fk_masked(*args, ~carry, T)
    assert np.array_equal(T, tree.fk(Q))


def plain_goals(reach, term, free):
    """The goal postures with every frame from tree.fk: the IK ends and the seeded postures
    around them within tol of the target, then those free (``free(Q)``)."""
    tree, eff, tol = MAN.tree, MAN.effector(term.effector), reach.eps / term.weight
    Q0, aims = reach._starts()
    Q = batched_ik(MAN, term.effector, reach.active, Q0, aims)[0]
    Q = Q[np.linalg.norm(eff.position(tree.fk(Q)) - term.target, axis=1) <= tol]
    act, per = list(reach.active), 16
    P = np.repeat(Q, per, axis=0)
    scale = tol * np.geomspace(0.25, 4.0, per)[np.tile(np.arange(per), len(Q))]
    P[:, act] += scale[:, None] * reach._child().normal(size=(len(P), len(act)))
    P = P[tree.within_limits(P)]
    P = P[np.linalg.norm(eff.position(tree.fk(P)) - term.target, axis=1) <= tol]
    Q = np.vstack([Q, P])
    return Q[free(Q)]


@pytest.mark.parametrize("active", [MAN.joints(["spine", "right_arm"]), MAN.joints(["right_arm"])])
def test_goal_postures_built_from_shared_frames_are_the_plain_ones(active):
    """The goals copy the frames the active joints do not move and build the effector's first:
    the same postures, in the same order, as building every frame of every posture."""
    tree = MAN.tree
    term = Reach("right_hand", MAN.effector("right_hand").position(MAN.fk(MAN.q_home))[0] + [0.3, -0.1, 0.25])
    shelf = Scene("shelf").add_box("shelf", (0.4, 0.4, 0.02), pose=np.array(
        [[1, 0, 0, term.target[0]], [0, 1, 0, term.target[1]], [0, 0, 1, term.target[2] - 0.12], [0, 0, 0, 1.0]]))
    checker = CollisionChecker(shelf, MAN.body)
    checks = []

    def free(Q, T=None):
        checks.append(np.array_equal(T, tree.fk(Q)))      # the frames handed over are fk's, bit for bit
        return ~checker.check(tree.fk(Q) if T is None else T).in_collision

    def fresh():
        return ReachPostures(MAN, (term,), active, MAN.q_home, 0.01, np.random.default_rng(4))

    first = fresh()
    got = first.goals(free)
    want = plain_goals(fresh(), term, lambda Q: ~checker.check(tree.fk(Q)).in_collision)
    assert checks == [True] and np.array_equal(got, want)
    (q, r), = first._solved[0]                 # the reach test settled, with the residual's own bits
    assert r == float(first._residual(term, q[None])[0])
    assert 0 < len(got) < len(fresh().goals(lambda Q, T: np.ones(len(Q), dtype=bool)))   # some hit the shelf


@pytest.mark.parametrize("active", [MAN.joints(["spine", "right_arm"]), MAN.joints(["right_arm"])])
def test_goal_postures_checked_only_for_the_pairs_the_active_joints_move_are_the_same(active):
    """With ``masked``, the goals' check gets the start's frames and the frames the active joints
    carry, builds each candidate's over the start's as it screens it, and screens only the pairs
    with a shape on them (``CollisionChecker.check_over``): the same goals as the whole check of
    every frame built (the other frames the start's bit for bit)."""
    tree = MAN.tree
    term = Reach("right_hand", MAN.effector("right_hand").position(MAN.fk(MAN.q_home))[0] + [0.3, -0.1, 0.25])
    shelf = Scene("shelf").add_box("shelf", (0.4, 0.4, 0.02), pose=np.array(
        [[1, 0, 0, term.target[0]], [0, 1, 0, term.target[1]], [0, 0, 1, term.target[2] - 0.12], [0, 0, 0, 1.0]]))
    checker = CollisionChecker(shelf, MAN.body)
    assert not checker.check(MAN.fk(MAN.q_home)).in_collision[0]          # the start is free
    carried = np.concatenate([[False], tree.arrays.moves[list(active)].any(axis=0)])
    seen = []

    def free(Q, T=None, moved=None, base=None):
        seen.append(moved)
        if base is not None:                 # the frames are base's with the moved ones built
            assert T is None and np.array_equal(base, tree.fk(MAN.q_home)[0])
            return ~checker.check_over(tree, base, Q, moved).in_collision
        assert np.array_equal(T[:, ~carried], np.broadcast_to(tree.fk(MAN.q_home)[0][~carried], T[:, ~carried].shape))
        return ~checker.check(T).in_collision

    def fresh():
        return ReachPostures(MAN, (term,), active, MAN.q_home, 0.01, np.random.default_rng(4))

    got, want = fresh().goals(free, masked=True), fresh().goals(free)
    assert np.array_equal(seen[0], carried) and seen[1] is None
    assert 0 < len(got) and np.array_equal(got, want)


def test_postures_drawn_around_solutions_are_numpys_bit_for_bit():
    """perturbed_in_limits: the repeat, the scaled noise on the active joints, the limits test
    and the effector's frame in one compiled pass, the same rows and bits as numpy's steps."""
    from kinematics.model.ik_kernels import perturbed_in_limits
    tree, eff = MAN.tree, MAN.effector("right_hand")
    active = MAN.joints(["spine", "right_arm"])
    act = list(active)
    per = 16
    Q = random_starts(MAN, active, MAN.q_home, 12, seed=5)
    scale = np.tile(0.4 * np.geomspace(0.25, 4.0, per), len(Q))     # wide: some leave the limits
    Z = np.random.default_rng(2).normal(size=(len(Q) * per, len(act)))
    want = np.repeat(Q, per, axis=0)
    want[:, act] += scale[:, None] * Z
    want = want[tree.within_limits(want)]
    moved = np.ascontiguousarray(tree.arrays.moves[act].any(axis=0))
    P, placed = np.empty((len(Q) * per, tree.n)), np.empty((len(Q) * per, 4, 4))
    k = perturbed_in_limits(Q, per, scale, Z, np.asarray(act, dtype=np.int64), tree.arrays, tree.fk(MAN.q_home)[0],
                            np.ascontiguousarray(tree.ancestors[eff.frame] & moved), eff.frame, P, placed)
    assert 0 < k == len(want) < len(P) and np.array_equal(P[:k], want)
    assert np.array_equal(placed[:k], tree.fk(want)[:, eff.frame])


def test_frames_over_the_start_posture_are_bitwise_the_full_fk():
    """fk_over / frame_over copy the frames the built joints do not move from T0's posture."""
    from kinematics.model.fk_kernels import fk_over, frame_over
    tree, eff = MAN.tree, MAN.effector("right_hand")
    active = MAN.joints(["spine", "right_arm"])
    Q = random_starts(MAN, active, MAN.q_home, 40, seed=6)
    moved = np.ascontiguousarray(tree.arrays.moves[list(active)].any(axis=0))
    assert 0 < moved.sum() < tree.n
    args = (tree.fk(MAN.q_home)[0], tree.arrays, Q)
    T = np.empty((len(Q), tree.n + 1, 4, 4))
    fk_over(*args, moved, T)
    assert np.array_equal(T, tree.fk(Q))
    placed = np.empty((len(Q), 4, 4))
    frame_over(*args, np.ascontiguousarray(tree.ancestors[eff.frame] & moved), eff.frame, placed)
    assert np.array_equal(placed, tree.fk(Q)[:, eff.frame])
