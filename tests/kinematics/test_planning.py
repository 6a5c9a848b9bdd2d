"""The greedy planner (paper Figs. 1 and 3): the rule it follows, its statuses, its objective."""

import dataclasses
import math

import numpy as np
import pytest

from kinematics import InputError, planar_robot
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import (
    Gaze,
    PlannerSettings,
    PlanningProblem,
    PlanStatus,
    Reach,
    SOOPlanner,
    plan,
    reach_radius,
)
from kinematics.scene import CollisionChecker, Scene, reference_in_collision

ROBOT = planar_robot((0.2, 0.1, 0.2))
GOAL = np.array([-0.25, 0.30, 0.0])
Q0 = np.radians([10.0, 20.0, 20.0])


def rrr_scene():
    s = Scene("two triangles and a block")
    s.add_prism("triangle", [[0.25, -0.30], [0.40, -0.30], [0.32, -0.15]], z=(-0.05, 0.05))
    s.add_prism("block", [[-0.095, 0.163], [-0.015, 0.163], [-0.015, 0.223], [-0.095, 0.223]], z=(-0.05, 0.05))
    return s


def free_candidates(robot, scene, q, dq, active):
    """Every in-limit q +- dq candidate and whether it is collision-free, by the plain reference."""
    cands = []
    for j in active:
        for sign in (1.0, -1.0):
            c = q.copy()
            c[j] += sign * dq
            if robot.tree.within_limits(c)[0]:
                cands.append(c)
    C = np.array(cands)
    return C, ~reference_in_collision(scene, robot.body, robot.fk(C))


def test_reaches_in_free_space_and_follows_the_greedy_rule():
    scene = rrr_scene()
    settings = PlannerSettings(step=0.08, eps=0.02)
    result = plan(ROBOT, CollisionChecker(scene, ROBOT.body), Q0, [Reach("tip", GOAL)], settings=settings)
    assert result.status is PlanStatus.REACHED and result.reached
    assert result.distance <= 0.02
    assert np.linalg.norm(result.effector_path[-1] - GOAL) == pytest.approx(result.distance)
    assert result.path.shape == (result.n_steps + 1, 3) and result.effector_path.shape == (result.n_steps + 1, 3)
    assert result.n_collision_checks > result.n_steps + 10     # the block turned candidates away
    # Every step moves one joint by exactly dq, to the free candidate nearest the target
    # (checked here against every candidate with the plain per-pair FCL reference).
    for k in range(result.n_steps):
        q, nxt = result.path[k], result.path[k + 1]
        moved = np.flatnonzero(np.abs(nxt - q) > 1e-12)
        assert len(moved) == 1 and abs(nxt[moved[0]] - q[moved[0]]) == pytest.approx(0.08)
        C, free = free_candidates(ROBOT, scene, q, 0.08, range(3))
        D = np.linalg.norm(ROBOT.effector("tip").position(ROBOT.fk(C)) - GOAL, axis=1)
        best = C[free][np.argmin(D[free])]
        assert np.allclose(best, nxt)
    assert np.allclose(result.distances, np.linalg.norm(result.effector_path - GOAL, axis=1))


def test_moves_farther_when_nearer_candidates_collide():
    scene = Scene().add_prism("block", [[-0.16, 0.211], [-0.08, 0.211], [-0.08, 0.271], [-0.16, 0.271]],
                              z=(-0.05, 0.05))
    r = plan(ROBOT, CollisionChecker(scene, ROBOT.body), Q0, [Reach("tip", GOAL)],
             settings=PlannerSettings(step=0.08, eps=0.02))
    assert r.status is PlanStatus.REACHED
    up = np.flatnonzero(np.diff(r.distances) > 0)
    assert len(up) >= 1                                 # it went farther at some step...
    for k in up:                                        # ...because every nearer candidate collided
        C, free = free_candidates(ROBOT, scene, r.path[k], 0.08, range(3))
        D = np.linalg.norm(ROBOT.effector("tip").position(ROBOT.fk(C)) - GOAL, axis=1)
        assert np.all(~free[D < r.distances[k]])


def test_plain_soo_stops_at_a_local_minimum_on_its_own_trajectory():
    # The tip is pinned between two walls with the target behind one of them.
    scene = Scene()
    scene.add_prism("upper", [[0.3, 0.06], [0.6, 0.06], [0.6, 0.2], [0.3, 0.2]], z=(-0.05, 0.05))
    scene.add_prism("lower", [[0.3, -0.2], [0.6, -0.2], [0.6, -0.06], [0.3, -0.06]], z=(-0.05, 0.05))
    target = np.array([0.1, 0.4, 0.0])
    r = plan(ROBOT, CollisionChecker(scene, ROBOT.body), np.zeros(3), [Reach("tip", target)],
             settings=PlannerSettings(step=0.08, eps=0.02))
    assert r.status is PlanStatus.NO_PATH
    assert r.interventions == ()
    # What the greedy would select next already lies on the trajectory.
    q = r.path[-1]
    C, free = free_candidates(ROBOT, scene, q, 0.08, range(3))
    if free.any():
        D = np.linalg.norm(ROBOT.effector("tip").position(ROBOT.fk(C)) - target, axis=1)
        nxt = C[free][np.argmin(D[free])]
        assert any(np.allclose(nxt, p, atol=1e-9) for p in r.path)


def test_invalid_start_unreachable_and_step_limit():
    scene = Scene().add_box("slab", (0.2, 0.2, 0.2), pose=np.array(
        [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    checker = CollisionChecker(scene, ROBOT.body)
    r = plan(ROBOT, checker, np.zeros(3), [Reach("tip", GOAL)])
    assert r.status is PlanStatus.INVALID_START and r.n_steps == 0
    free = CollisionChecker(Scene(), ROBOT.body)
    r = plan(ROBOT, free, np.array([0.0, 0.0, 4.0]), [Reach("tip", GOAL)])
    assert r.status is PlanStatus.INVALID_START          # outside the joint limits
    r = plan(ROBOT, free, np.zeros(3), [Reach("tip", [0.0, 0.6, 0.0])])
    assert r.status is PlanStatus.OUT_OF_REACH
    r = plan(ROBOT, free, np.zeros(3), [Reach("tip", [0.0, 0.6, 0.0])], active=(1, 2))
    assert r.status is PlanStatus.OUT_OF_REACH
    r = plan(ROBOT, free, Q0, [Reach("tip", GOAL)], settings=PlannerSettings(step=0.01, eps=0.001, max_steps=7))
    assert r.status is PlanStatus.BUDGET_SPENT and r.n_steps == 7


def test_reach_radius_is_the_sum_of_link_lengths():
    centre, radius = reach_radius(ROBOT, "tip", (0, 1, 2), Q0)
    assert radius == pytest.approx(0.5) and centre == pytest.approx(np.zeros(3))
    centre, radius = reach_radius(ROBOT, "tip", (2,), Q0)
    assert radius == pytest.approx(0.2)


def test_reach_radius_asked_again_gives_the_kept_answer_and_a_new_posture_a_new_one():
    from kinematics.planning.reach import _reach_radius
    first = reach_radius(ROBOT, "tip", (1, 2), Q0)
    again = reach_radius(ROBOT, "tip", (1, 2), Q0.copy())
    assert again is first and not first[0].flags.writeable      # kept, and shared read-only
    computed = _reach_radius(ROBOT, "tip", (1, 2), Q0)
    assert np.array_equal(first[0], computed[0]) and first[1] == computed[1]
    moved = reach_radius(ROBOT, "tip", (1, 2), Q0 + [0.3, 0.0, 0.0])
    assert not np.array_equal(moved[0], first[0]) and moved[1] == pytest.approx(first[1])
    for bad in ([np.nan, 0.0, 0.0], "abc", [0.0, 0.0]):
        with pytest.raises(InputError, match="^Q="):           # tree.fk's field, as before the cache
            reach_radius(ROBOT, "tip", (1, 2), bad)


def test_inactive_joints_stay_put_and_the_result_is_deterministic():
    checker = CollisionChecker(rrr_scene(), ROBOT.body)
    a = plan(ROBOT, checker, Q0, [Reach("tip", [0.2, 0.25, 0.0])], active=(0, 2),
             settings=PlannerSettings(step=0.05, eps=0.02))
    assert np.all(a.path[:, 1] == Q0[1])
    b = plan(ROBOT, checker, Q0, [Reach("tip", [0.2, 0.25, 0.0])], active=(0, 2),
             settings=PlannerSettings(step=0.05, eps=0.02))
    assert np.array_equal(a.path, b.path)


def test_hand_and_gaze_on_the_mannequin():
    m = mannequin(Anthropometry(1.755, 84.6, "male"))
    scene = Scene().add_box("shelf", (0.4, 0.6, 0.05), pose=np.array(
        [[1, 0, 0, 0.75], [0, 1, 0, -0.2], [0, 0, 1, 0.9], [0, 0, 0, 1.0]]))
    target = np.array([0.45, -0.25, 1.15])
    checker = CollisionChecker(scene, m.body)
    active = m.joints(["spine", "neck", "right_arm"])
    terms = [Reach("right_hand", target), Gaze(target, weight=0.05)]
    r = plan(m, checker, m.q_home, terms, active=active, settings=PlannerSettings(step=0.04, eps=0.02))
    assert r.status is PlanStatus.REACHED
    T = m.fk(r.path[-1])
    eye = m.effector("eyes")
    to = target - eye.position(T)[0]
    angle = math.acos(eye.world_direction(T)[0] @ to / np.linalg.norm(to))
    hand = np.linalg.norm(m.effector("right_hand").position(T)[0] - target)
    assert hand + 0.05 * angle == pytest.approx(r.distance)
    assert math.degrees(angle) < 25
    # the left arm and the legs never moved
    still = list(m.joints(["left_arm", "right_leg", "left_leg"]))
    assert np.array_equal(r.path[:, still], np.broadcast_to(m.q_home[still], (len(r.path), len(still))))


def test_bad_input():
    checker = CollisionChecker(Scene(), ROBOT.body)
    with pytest.raises(InputError, match="target"):
        plan(ROBOT, checker, Q0, [Reach("tip", [np.nan, 0, 0])])
    with pytest.raises(InputError, match="step"):
        PlannerSettings(step=0.0)
    with pytest.raises(InputError, match="step"):
        PlannerSettings(step=-0.1)
    with pytest.raises(InputError, match="eps"):
        PlannerSettings(eps=float("nan"))
    with pytest.raises(InputError, match="effector"):
        plan(ROBOT, checker, Q0, [Reach("hand", GOAL)])
    with pytest.raises(InputError, match="gaze effector"):
        plan(ROBOT, checker, Q0, [Gaze(GOAL, effector="tip")])
    with pytest.raises(InputError, match="active"):
        plan(ROBOT, checker, Q0, [Reach("tip", GOAL)], active=(0, 5))
    with pytest.raises(InputError, match="q_start"):
        plan(ROBOT, checker, np.zeros(4), [Reach("tip", GOAL)])
    with pytest.raises(InputError, match="terms"):
        plan(ROBOT, checker, Q0, [])
    with pytest.raises(InputError, match="rng"):
        SOOPlanner(checker).solve(PlanningProblem(ROBOT, Q0, (Reach("tip", GOAL),)), rng=42)


def _densified_collides(robot, scene, path, res=0.005):
    steps = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        k = max(1, int(np.ceil(np.abs(b - a).max() / res)))
        steps.extend(a + (b - a) * (np.arange(1, k + 1)[:, None] / k))
    return reference_in_collision(scene, robot.body, robot.fk(np.array(steps))).any()


def test_motions_are_checked_between_postures():
    # A thin slat across the tip's way: with long steps and postures-only checks (the paper's
    # rule) the link jumps through it; with motion checks it never does.
    scene = Scene().add_prism("slat", [[0.30, 0.10], [0.50, 0.10], [0.50, 0.108], [0.30, 0.108]], z=(-0.05, 0.05))
    target = np.array([0.25, 0.35, 0.0])
    paper = plan(ROBOT, CollisionChecker(scene, ROBOT.body), np.zeros(3), [Reach("tip", target)],
                 settings=PlannerSettings(step=0.3, eps=0.02, motion_resolution=None))
    assert _densified_collides(ROBOT, scene, paper.path)
    checked = plan(ROBOT, CollisionChecker(scene, ROBOT.body), np.zeros(3), [Reach("tip", target)],
                   settings=PlannerSettings(step=0.3, eps=0.02))
    assert not _densified_collides(ROBOT, scene, checked.path)
    assert checked.n_collision_checks > paper.n_collision_checks


def test_time_limit_and_settings():
    r = plan(ROBOT, CollisionChecker(Scene(), ROBOT.body), Q0, [Reach("tip", GOAL)],
             settings=PlannerSettings(step=0.001, eps=0.001, max_seconds=1e-4))
    assert r.status is PlanStatus.BUDGET_SPENT and r.seconds < 1.0
    s = dataclasses.replace(PlannerSettings(eps=0.01), eps=0.1)
    assert s.escape_distance == pytest.approx(0.05)
    with pytest.raises(InputError, match="max_seconds"):
        PlannerSettings(max_seconds=0)
    with pytest.raises(InputError, match="motion_resolution"):
        PlannerSettings(motion_resolution=-1)
