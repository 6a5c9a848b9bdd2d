"""Distinct trajectory solutions and a path's clearance from the scene (ergo.solutions)."""

import fcl
import numpy as np
import pytest

from ergo.solutions import (
    PROBE_RADIUS,
    clearance_postures,
    distinct_solutions,
    frechet_coupling,
    path_clearance,
    probe_checker,
    probe_free,
    resample_by_arc_length,
    same_way,
)
from kinematics import InputError, planar_robot
from kinematics.planning import PlannerSettings, PlanStatus, Reach, plan
from kinematics.scene import CollisionChecker, Scene
from kinematics.scene.poses import pose

ROBOT = planar_robot((0.2, 0.2, 0.25))      # links are boxes 0.02 m wide, along x at q = 0
TARGET = [0.45, 0.0, 0.0]
SETTINGS = PlannerSettings(step=0.04, eps=0.02, max_steps=300)
ABOVE, BELOW = np.array([1.6, -0.6, -0.6]), np.array([-1.6, 0.6, 0.6])   # elbow up / elbow down


def _plan(scene: Scene, q0: np.ndarray, seed: int = 1) -> np.ndarray:
    """A reaching plan's effector path."""
    r = plan(ROBOT, CollisionChecker(scene, ROBOT.body), q0, [Reach("tip", TARGET)], settings=SETTINGS,
             rng=np.random.default_rng(seed))
    assert r.status is PlanStatus.REACHED
    return r.effector_path


def test_resampling_by_arc_length_is_even_and_keeps_the_ends():
    path = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 3.0, 0]])      # 4 m long, a corner at 1 m
    r = resample_by_arc_length(path, 5)
    assert np.allclose(r, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 2, 0], [1, 3, 0]])
    assert np.allclose(resample_by_arc_length(np.zeros((3, 3)), 4), 0.0)   # a path that does not move
    for bad in (np.zeros((0, 3)), np.zeros((3, 2)), [[0.0, np.nan, 0.0]]):
        with pytest.raises(InputError, match="effector path"):
            resample_by_arc_length(bad, 4)


def _brute_frechet(A: np.ndarray, B: np.ndarray) -> float:
    """The least, over every monotone coupling, of its largest gap: the definition, enumerated."""
    best = np.inf

    def walk(i, j, worst):
        nonlocal best
        worst = max(worst, float(np.linalg.norm(A[i] - B[j])))
        if worst >= best:
            return
        if (i, j) == (len(A) - 1, len(B) - 1):
            best = worst
            return
        for a, b in ((i + 1, j), (i, j + 1), (i + 1, j + 1)):
            if a < len(A) and b < len(B):
                walk(a, b, worst)

    walk(0, 0, 0.0)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_frechet_coupling_is_monotone_and_as_short_as_the_enumerated_definition(seed):
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(rng.integers(1, 7), 3)), rng.normal(size=(rng.integers(1, 7), 3))
    d, pairs = frechet_coupling(A, B)
    assert d == pytest.approx(_brute_frechet(A, B), abs=1e-12)
    assert tuple(pairs[0]) == (0, 0) and tuple(pairs[-1]) == (len(A) - 1, len(B) - 1)
    steps = np.diff(pairs, axis=0)
    assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1)
    assert np.linalg.norm(A[pairs[:, 0]] - B[pairs[:, 1]], axis=1).max() == pytest.approx(d, abs=1e-12)


def test_a_post_between_two_approaches_makes_two_ways_in():
    # the tip comes from above (y > 0.3) or from below (y < -0.3) to (0.45, 0, 0); a post on
    # the x axis short of the target stands between the two ways
    post = Scene().add_box("post", (0.03, 0.03, 0.2), pose(0.35))
    above, below = _plan(post, ABOVE), _plan(post, BELOW)
    assert above[0, 1] > 0.3 and below[0, 1] < -0.3
    probe = probe_checker(post)
    assert not same_way(above, below, probe)
    # the same plan again, a start a few degrees away, and the path sampled three times as
    # densely take the same way
    near, dense = _plan(post, ABOVE + 0.05), np.repeat(above, 3, axis=0)
    assert distinct_solutions([above, below, _plan(post, ABOVE), near, dense], probe) == [0, 1, 0, 0, 0]
    assert distinct_solutions([], probe) == []
    # without the post the hand slides from one way to the other: one solution
    assert distinct_solutions([_plan(Scene(), ABOVE), _plan(Scene(), BELOW)], probe_checker(Scene())) == [0, 0]


def test_the_probe_is_a_sphere_of_its_radius_and_a_hand_on_a_surface_does_not_block():
    probe = probe_checker(Scene().add_box("wall", (0.1, 1.0, 1.0)))          # faces at x = +-0.05
    x = 0.05 + PROBE_RADIUS + np.array([-1e-3, 1e-3])
    assert probe_free(probe, np.column_stack([x, [0, 0], [0, 0]])).tolist() == [False, True]
    # two paths ending at a point on the wall's face, from either side of a fin: blocked by the
    # fin, not by the face the hands end on
    fin = Scene().add_box("wall", (0.1, 1.0, 1.0)).add_box("fin", (0.3, 0.005, 0.3), pose(0.25))
    left = np.array([[0.4, 0.2, 0.0], [0.06, 0.05, 0.0], [0.05, 0.0, 0.0]])
    right = left * [1, -1, 1]
    assert not same_way(left, right, probe_checker(fin))
    assert same_way(left, right, probe)                 # no fin: the face alone does not part them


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
