"""The free start: rest postures derived from the person's own lengths (seated: hands resting on
the thighs; standing: arms hanging), a start in collision moved to the nearest free posture of a
fixed search, and the pairs a failed plan names (``kinematics.planning.start``, ``.blocking``)."""

import numpy as np
import pytest

from kinematics.model import Population
from kinematics.model.human import REST_GAP
from kinematics.planning import PlannerSettings, PlanStatus, Reach, free_start, plan
from kinematics.scene import CollisionChecker, Scene

PEOPLE = list(Population.ansur_percentiles(["F5", "F50", "M50", "M95"], posture="seated"))
SAMPLED = list(Population.sampled(6, seed=3, posture="seated"))


def _box(scene: Scene, name: str, size, centre) -> None:
    P = np.eye(4)
    P[:3, 3] = centre
    scene.add_box(name, size, P)


def _segment(model, T, name):
    s = model.body.shape(name)
    return [(T[s.frame] @ np.r_[p, 1.0])[:3] for p in (s.p0, s.p1)]


@pytest.mark.parametrize("posture", ["seated", "standing"])
@pytest.mark.parametrize("person", PEOPLE + SAMPLED, ids=lambda m: m.label)
def test_the_rest_posture_lies_just_clear_of_the_body_for_every_size(person, posture):
    m = person.with_posture(posture)
    T = m.fk(m.q_home[None])
    report = CollisionChecker(Scene("empty"), m.body, self_collision=True).check(T, distance=True)
    assert not report.in_collision[0]
    hip = T[0, m.tree.index("right_hip_flexion") + 1, :3, 3]
    _, hand_end = _segment(m, T[0], "right_hand")
    _, knee = _segment(m, T[0], "right_thigh")
    if posture == "seated" and hand_end[0] > knee[0]:
        # a long hand overhangs the knee, where the thigh's cap falls away: clear, by a little more
        assert REST_GAP <= report.min_distance[0] < REST_GAP + 5e-3
    else:
        assert report.min_distance[0] == pytest.approx(REST_GAP, abs=1e-3)     # just above, not floating
    if posture == "seated":      # the hand rests on the thigh, thumb up: over its axis, the gap above its top
        _, ulnar_end = _segment(m, T[0], "right_hand_ulnar")
        lift = m.anthropometry.radius("thigh") + m.anthropometry.length("hand_thickness") / 2 + REST_GAP
        assert hand_end[1] == pytest.approx(hip[1], abs=1e-6)
        assert ulnar_end[2] - hip[2] == pytest.approx(lift, abs=1e-6)
        assert 0 < hand_end[0] - hip[0] < m.anthropometry.length("thigh") + m.anthropometry.radius("thigh")
    else:                        # hanging at the side, below the hips
        assert hand_end[2] < hip[2] and abs(hand_end[1]) > abs(hip[1])


def _keyboard_over_the_hands(m) -> Scene:
    """A slab where the resting right hand is: the start collides."""
    T = m.fk(m.q_home[None])[0]
    _, end = _segment(m, T, "right_hand")
    s = Scene("slab")
    _box(s, "slab", (0.12, 0.12, 0.02), end + [0.0, 0.0, 0.03])
    return s


@pytest.mark.parametrize("person", [PEOPLE[0], PEOPLE[-1]], ids=lambda m: m.label)
def test_a_start_in_collision_moves_to_a_free_posture_nearby_and_says_from_what(person):
    scene = _keyboard_over_the_hands(person)
    checker = CollisionChecker(scene, person.body)
    upper = person.joints(["spine", "neck", "right_arm", "left_arm"])
    fit = free_start(person, checker, person.q_home, upper)
    assert fit.fits and fit.moved and fit.collision[0][1] == "slab"
    assert fit.collision[0][0] in {"right_hand", "right_hand_radial", "right_hand_ulnar"}   # a hand's capsule
    assert not checker.check(person.fk(fit.q[None])).in_collision[0]
    assert np.array_equal(fit.requested, person.q_home)
    assert 0 < fit.displacement < np.radians(45)
    moved = np.flatnonzero(fit.q != fit.requested)
    assert set(moved) <= set(upper) and fit.moved_joint(person) in person.tree.names
    again = free_start(person, checker, person.q_home, upper)
    assert np.array_equal(again.q, fit.q)                  # a fixed search: the same start every time
    # a free start is kept as it is
    free = free_start(person, CollisionChecker(Scene("empty"), person.body), person.q_home, upper)
    assert free.fits and not free.moved and np.array_equal(free.q, person.q_home) and free.displacement == 0


def test_a_body_through_the_desk_does_not_fit_and_names_the_pair():
    m = PEOPLE[-1]
    s = Scene("low desk")
    _box(s, "desk_top", (0.8, 1.4, 0.03), (0.55, 0.0, m.tree.base[2, 3]))     # through the thighs
    checker = CollisionChecker(s, m.body)
    fit = free_start(m, checker, m.q_home, m.joints(["spine", "neck", "right_arm", "left_arm"]))
    assert not fit.fits and not fit.moved and fit.collision[0] == ("right_thigh", "desk_top")
    result = plan(m, checker, m.q_home, [Reach("right_hand", [0.5, -0.2, 1.0])], active=m.joints(["right_arm"]))
    assert result.status is PlanStatus.INVALID_START
    assert result.collision is not None and result.collision[1] == "desk_top"


def test_a_no_path_names_the_pair_that_blocked_the_closest_posture():
    m = PEOPLE[2].with_posture("standing")
    T = m.fk(m.q_home[None])[0]
    shoulder = T[m.tree.index("right_shoulder_flexion") + 1, :3, 3]
    target = shoulder + [0.55, 0.0, -0.15]
    s = Scene("panel")
    _box(s, "panel", (0.01, 0.6, 0.8), shoulder + [0.35, 0.0, -0.2])     # between the hand and the target
    checker = CollisionChecker(s, m.body)
    result = plan(m, checker, m.q_home, [Reach("right_hand", target)], active=m.joints(["right_arm"]),
                  settings=PlannerSettings(step=0.05, eps=0.02, max_steps=400))
    assert result.status is PlanStatus.NO_PATH
    assert result.collision is not None and result.collision[1] == "panel"
    assert result.collision[0] in ("right_upper_arm", "right_forearm", "right_hand")


def test_a_start_outside_the_joint_limits_is_an_input_error():
    m = PEOPLE[0]
    q = m.q_home.copy()
    q[m.tree.index("right_elbow_flexion")] = -0.5
    with pytest.raises(ValueError, match="q_start.*right_elbow_flexion"):
        free_start(m, CollisionChecker(Scene("empty"), m.body), q, m.joints(["right_arm"]))
