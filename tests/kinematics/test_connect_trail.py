"""The complete agent's start tree is rooted along the trajectory so far: the greedy descent can
lead into a pocket that its start lies outside of (kinematics.planning.connect)."""

import math

import numpy as np

from kinematics import planar_robot
from kinematics.planning import ConnectEscape, CooperationPolicy, PlannerSettings, PlanStatus, Reach, plan
from kinematics.planning.connect import _spaced
from kinematics.scene import CollisionChecker, Scene
from kinematics.scene.collision import reference_in_collision

# A scene of bench/vs_ompl.py's generator (seed 4, scene 37), copied here: a triangle and a block
# beside the destination; the greedy descent from the start folds the arm into a pocket.
ROBOT = planar_robot((0.2, 0.2, 0.25))
Q0 = np.array([3.056787818304328, 0.6215621209364044, -2.2472571340860896])
GOAL = np.array([-0.2494541462080024, -0.066802045408246, 0.0])
POLYGONS = ([[-0.1878, 0.1992], [-0.3522, 0.1678], [-0.1989, 0.144]],
            [[-0.4543, 0.1494], [-0.4569, 0.0757], [-0.3936, 0.0735], [-0.391, 0.1471]])
SETTINGS = PlannerSettings(step=0.08, eps=0.02)


def scene() -> Scene:
    s = Scene("pocket")
    for k, P in enumerate(POLYGONS):
        s.add_prism(f"obstacle_{k}", P, z=(-0.05, 0.05))
    return s


def test_connect_rooted_along_the_trajectory_joins_within_a_small_budget_on_most_seeds():
    sc = scene()
    checker = CollisionChecker(sc, ROBOT.body)
    reached = 0
    for seed in range(6):
        r = plan(ROBOT, checker, Q0, [Reach("tip", GOAL)], settings=SETTINGS,
                 policy=CooperationPolicy([], final=ConnectEscape(max_nodes=300)), rng=np.random.default_rng(seed))
        if r.status is PlanStatus.REACHED:
            reached += 1
            # the path handed back (walking the trajectory back first) is free, motions included
            path = r.path
            dense = [path[:1]]
            for a, b in zip(path[:-1], path[1:], strict=True):
                k = max(1, math.ceil(np.abs(b - a).max() / SETTINGS.motion_resolution - 1e-9))
                dense.append(a + np.arange(1, k + 1)[:, None] / k * (b - a))
            assert not reference_in_collision(sc, ROBOT.body, ROBOT.fk(np.vstack(dense))).any()
            assert np.linalg.norm(ROBOT.effector("tip").position(ROBOT.fk(path[-1]))[0] - GOAL) <= SETTINGS.eps
    # rooted at the stuck posture alone, 1 seed of 6 joined within 300 nodes
    assert reached >= 4


def test_spaced_keeps_the_ends_and_postures_a_gap_apart_along_the_trail():
    trail = np.c_[np.linspace(0.0, 1.0, 11), np.zeros(11)]          # steps of 0.1
    assert _spaced(trail, 0.3).tolist() == [0, 3, 6, 9, 10]
    assert _spaced(trail, 5.0).tolist() == [0, 10]
    assert _spaced(trail[:1], 0.3).tolist() == [0]
