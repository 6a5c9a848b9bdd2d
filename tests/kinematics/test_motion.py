"""The motion helpers (``kinematics.planning.motion``): a shortcut path keeps its ends, moves in
steps no larger than asked, stays collision-free, and cuts a detour that free space allows."""

import numpy as np

from kinematics import planar_robot
from kinematics.planning.motion import segment, shortcut
from kinematics.scene import CollisionChecker, Scene


def _detour(q0, stops, step):
    path = [q0[None]]
    for a, b in zip([q0, *stops[:-1]], stops, strict=True):
        path.append(segment(a, b, step))
    return np.vstack(path)


def _pose(x, y):
    P = np.eye(4)
    P[:3, 3] = x, y, 0.0
    return P


def test_a_segment_ends_exactly_where_asked_in_steps_no_larger_than_asked():
    q0, q1 = np.zeros(3), np.array([0.3, -0.1, 1 / 3])
    seg = segment(q0, q1, 0.05)
    assert np.array_equal(seg[-1], q1) and np.abs(np.diff(np.vstack([q0, seg]), axis=0)).max() <= 0.05 + 1e-12


def test_a_detour_in_free_space_is_cut_to_a_straight_move():
    robot = planar_robot((0.2, 0.2, 0.25))
    checker = CollisionChecker(Scene("empty"), robot.body)
    q0, via, q1 = np.zeros(3), np.array([1.2, -0.8, 0.6]), np.array([0.4, 0.2, -0.2])
    path = _detour(q0, [via, q1], 0.05)
    cut = shortcut(robot, checker, path, 0.05)
    assert np.array_equal(cut[0], q0) and np.array_equal(cut[-1], q1)
    assert len(cut) < len(path) / 3
    assert np.abs(np.diff(cut, axis=0)).max() <= 0.05 + 1e-12
    straight = np.vstack([q0[None], segment(q0, q1, 0.05)])
    assert np.allclose(cut, straight)
    assert np.array_equal(shortcut(robot, checker, path, 0.05), cut)          # the same every time


def test_a_shortcut_goes_round_what_blocks_the_straight_move():
    robot = planar_robot((0.2, 0.2, 0.25))
    scene = Scene("post")
    scene.add_box("post", (0.02, 0.02, 0.2), _pose(0.62 * np.cos(0.5), 0.62 * np.sin(0.5)))
    checker = CollisionChecker(scene, robot.body)
    q0, q1 = np.array([-0.2, 0.0, 0.0]), np.array([1.2, 0.0, 0.0])      # the straight arm sweeps through it
    assert checker.check(robot.fk(np.vstack([q0, segment(q0, q1, 0.05)]))).in_collision.any()
    # fold the arm back, turn it past the post, then unfold it: a long way round
    path = _detour(q0, [np.array([-0.2, 2.6, 0.0]), np.array([1.2, 2.6, 0.0]), q1], 0.05)
    assert not checker.check(robot.fk(path)).in_collision.any()
    cut = shortcut(robot, checker, path, 0.05)
    assert np.array_equal(cut[0], q0) and np.array_equal(cut[-1], q1) and len(cut) < len(path)
    assert not checker.check(robot.fk(cut)).in_collision.any()
    assert np.abs(np.diff(cut, axis=0)).max() <= 0.05 + 1e-12
