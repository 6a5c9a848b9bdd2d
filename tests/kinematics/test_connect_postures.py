"""RRT-Connect between two given postures (``kinematics.planning.connect.connect_postures``): the
way it finds is collision-free, in steps of at most ``step``, ends exactly at the goal, is the
same for the same Generator, and there is none when the goal is walled off."""

import numpy as np

from kinematics.model.robots import planar_robot
from kinematics.planning.connect import connect_postures
from kinematics.scene import CollisionChecker, Scene


def _pose(x: float, y: float) -> np.ndarray:
    P = np.eye(4)
    P[:3, 3] = x, y, 0.0
    return P


def _setup(*walls):
    robot = planar_robot((0.2, 0.1, 0.2))
    scene = Scene("rrr")
    for name, size, at in walls:
        scene.add_box(name, size, _pose(*at))
    return robot, CollisionChecker(scene, robot.body)


def test_the_way_goes_around_what_the_straight_move_hits():
    robot, checker = _setup(("post", (0.05, 0.05, 0.2), (0.0, 0.35)))
    a, b = np.array([0.3, 0.0, 0.0]), np.array([2.8, 0.0, 0.0])      # the straight sweep meets the post
    straight = np.linspace(a, b, 60)
    assert checker.check(robot.fk(straight)).in_collision.any()
    assert not checker.check(robot.fk(np.stack([a, b]))).in_collision.any()
    way = connect_postures(robot, checker, (0, 1, 2), a, b, step=0.05, resolution=0.02,
                           rng=np.random.default_rng(4))
    assert way is not None and np.array_equal(way[-1], b)
    assert not checker.check(robot.fk(way)).in_collision.any()
    assert np.abs(np.diff(np.vstack([a, way]), axis=0)).max() <= 0.05 + 1e-12
    again = connect_postures(robot, checker, (0, 1, 2), a, b, step=0.05, resolution=0.02,
                             rng=np.random.default_rng(4))
    assert np.array_equal(way, again)


def test_no_way_to_a_goal_walled_off():
    # the base joint alone moves: the post between the two angles cannot be passed
    robot, checker = _setup(("post", (0.05, 0.05, 0.2), (0.0, 0.35)))
    a, b = np.array([0.3, 0.0, 0.0]), np.array([2.8, 0.0, 0.0])
    assert connect_postures(robot, checker, (0,), a, b, step=0.05, resolution=0.02,
                            rng=np.random.default_rng(1), max_nodes=300) is None
