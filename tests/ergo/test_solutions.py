"""Distinct trajectory solutions and a path's clearance from the scene (ergo.solutions)."""

import fcl
import numpy as np
import pytest

from ergo.solutions import (
    clearance_postures,
    distinct_solutions,
    path_clearance,
    path_gap,
    resample_by_arc_length,
)
from kinematics import InputError, planar_robot
from kinematics.planning import PlannerSettings, PlanStatus, Reach, plan
from kinematics.scene import CollisionChecker, Scene

ROBOT = planar_robot((0.2, 0.2, 0.25))      # links are boxes 0.02 m wide, along x at q = 0
TARGET = [0.45, 0.0, 0.0]
SETTINGS = PlannerSettings(step=0.04, eps=0.02, max_steps=300)
ABOVE, BELOW = np.array([1.6, -0.6, -0.6]), np.array([-1.6, 0.6, 0.6])   # elbow up / elbow down


def _tip_path(q0: np.ndarray, seed: int = 1) -> np.ndarray:
    r = plan(ROBOT, CollisionChecker(Scene(), ROBOT.body), q0, [Reach("tip", TARGET)], settings=SETTINGS,
             rng=np.random.default_rng(seed))
    assert r.status is PlanStatus.REACHED
    return r.effector_path


def test_resampling_by_arc_length_is_even_and_keeps_the_ends():
    path = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 3.0, 0]])      # 4 m long, a corner at 1 m
    r = resample_by_arc_length(path, 5)
    assert np.allclose(r, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 2, 0], [1, 3, 0]])
    assert np.allclose(resample_by_arc_length(np.zeros((3, 3)), 4), 0.0)   # a path that does not move


def test_two_approaches_around_the_arm_count_twice_and_a_repeat_once():
    above, below = _tip_path(ABOVE), _tip_path(BELOW)
    assert above[0, 1] > 0.3 and below[0, 1] < -0.3           # one comes from above, one from below
    assert path_gap(above, below) > 0.5
    assert distinct_solutions([above, below], 0.05) == [0, 1]
    # the same plan again, and the same path sampled three times as densely, are the same solution
    assert distinct_solutions([above, below, _tip_path(ABOVE), np.repeat(above, 3, axis=0)], 0.05) == [0, 1, 0, 0]
    assert distinct_solutions([], 0.05) == []
    assert distinct_solutions([above, below], 10.0) == [0, 0]  # a loose tolerance merges them


@pytest.mark.parametrize("bad", [-0.01, float("nan"), "5 cm"])
def test_a_bad_tolerance_is_refused_by_name(bad):
    with pytest.raises(InputError, match="distinct_tolerance"):
        distinct_solutions([np.zeros((2, 3))], bad)


def test_clearance_is_the_known_gap_and_fcl_agrees():
    # the arm stretched along x (links 0.02 m wide), a ball of radius 0.05 m centred 0.2 m off it
    scene = Scene().add_sphere("ball", 0.05, (0.25, 0.2, 0.0))
    gap = 0.2 - 0.01 - 0.05
    checker = CollisionChecker(scene, ROBOT.body)
    assert path_clearance(ROBOT, checker, np.zeros((1, 3))) == pytest.approx(gap, abs=1e-6)
    # independently: fresh FCL objects for the middle link, a box from 0.2 to 0.4 m along x
    link = fcl.CollisionObject(fcl.Box(0.2, 0.02, 0.02), fcl.Transform(np.array([0.3, 0.0, 0.0])))
    ball = fcl.CollisionObject(fcl.Sphere(0.05), fcl.Transform(np.array([0.25, 0.2, 0.0])))
    assert fcl.distance(link, ball, fcl.DistanceRequest(), fcl.DistanceResult()) == pytest.approx(gap, abs=1e-6)
    # a path: the least over its postures; touching gives 0; nothing to hit gives inf
    swing = np.array([[0.0, 0, 0], [0.3, 0, 0], [0.7, 0, 0]])
    assert path_clearance(ROBOT, checker, swing) < gap
    assert path_clearance(ROBOT, checker, np.array([[np.arctan2(0.2, 0.25), 0, 0]])) == 0.0
    assert path_clearance(ROBOT, CollisionChecker(Scene(), ROBOT.body), swing) == np.inf


def test_long_paths_are_measured_on_at_most_twenty_postures_ends_included():
    assert clearance_postures(7).tolist() == list(range(7))
    idx = clearance_postures(400)
    assert len(idx) == 20 and idx[0] == 0 and idx[-1] == 399
