"""Anatomical angles on postures whose angles are known by construction."""

import math

import numpy as np
import pytest

from ergo import rula
from ergo.evaluate import EvaluationSettings, _rula_input
from ergo.posture import END_ON_FROM_LATERAL, mannequin_posture, planar_arm_posture
from ergo.sight import point_target
from ergo.visibility import model_object_visibility
from kinematics import InputError
from kinematics.model import JOINT_NAMES, Anthropometry, Side, mannequin

M = mannequin(Anthropometry(1.755, 84.6, "male"))
SEATED = M.with_posture("seated")


def q(base=None, **deg):
    v = np.zeros(28) if base is None else base.copy()
    for name, d in deg.items():
        v[JOINT_NAMES.index(name)] = math.radians(d)
    return v


def deg(x):
    return np.degrees(x)


def test_zero_posture_is_neutral():
    p = mannequin_posture(M, np.zeros(28))
    for name in ("upper_arm_flexion", "upper_arm_abduction", "lower_arm_flexion", "wrist_flexion",
                 "wrist_deviation", "wrist_twist", "neck_flexion", "neck_side_bend", "neck_twist",
                 "trunk_flexion", "trunk_side_bend", "trunk_twist"):
        assert np.allclose(getattr(p, name), 0.0, atol=1e-12), name
    assert not p.shoulder_raised.any() and not p.arm_across_midline.any() and not p.arm_out_to_side.any()
    assert p.legs_supported.all() and not p.seated and p.n_frames == 1


@pytest.mark.parametrize("angle", [-40, 20, 45, 90, 135, 170])
def test_upper_arm_flexion_in_the_sagittal_plane(angle):
    p = mannequin_posture(M, q(right_shoulder_flexion=angle, left_shoulder_flexion=angle / 2))
    assert deg(p.upper_arm_flexion[0, 0]) == pytest.approx(angle)
    assert deg(p.upper_arm_flexion[1, 0]) == pytest.approx(angle / 2)
    assert deg(p.upper_arm_abduction[0, 0]) == pytest.approx(0.0, abs=1e-9)
    assert p.shoulder_raised[0, 0] == (abs(angle) > 90)


@pytest.mark.parametrize("angle", [15, 60, 90])
def test_abduction_out_of_the_sagittal_plane(angle):
    p = mannequin_posture(M, q(right_shoulder_abduction=angle, left_shoulder_abduction=angle))
    assert deg(p.upper_arm_abduction[:, 0]) == pytest.approx([angle, angle])
    assert deg(p.upper_arm_elevation[:, 0]) == pytest.approx([angle, angle])
    assert p.arm_out_to_side[:, 0].tolist() == [angle >= 60] * 2


def _upper_arm_score(Q) -> np.ndarray:
    """(2, F) RULA upper-arm scores of postures Q, through evaluate's reading of the frames."""
    p = mannequin_posture(M, np.atleast_2d(Q))
    return rula.score(_rula_input(p, EvaluationSettings(), Side.RIGHT, 0.0, 0.0)).upper_arm


# A trunk flexed, side-bent and twisted: the arm's angles are read in the trunk's planes.
TRUNK = dict(spine_flexion=25, spine_lateral_bend=-10, spine_rotation=30)


@pytest.mark.parametrize("trunk", [{}, TRUNK])
def test_arm_raised_sideways_is_abduction_not_flexion(trunk):
    # RULA (McAtamney & Corlett 1993): 90 deg of abduction and no flexion is the -20..20 flexion
    # band (1), +1 abducted = 2; read as elevation it was the 45-90 band (3), +1 = 4.
    Q = q(q(**trunk), right_shoulder_abduction=90, left_shoulder_abduction=90)
    p = mannequin_posture(M, Q)
    assert deg(p.upper_arm_abduction[:, 0]) == pytest.approx([90, 90])
    assert deg(p.upper_arm_flexion[:, 0]) == pytest.approx([0, 0], abs=1e-9)
    assert not p.shoulder_raised.any()            # at 90 deg, not beyond
    assert _upper_arm_score(Q)[:, 0].tolist() == [2, 2]


@pytest.mark.parametrize("trunk", [{}, TRUNK])
def test_arm_raised_forward_is_flexion(trunk):
    Q = np.stack([q(q(**trunk), right_shoulder_flexion=a) for a in (15, 40, 60, 100)])
    p = mannequin_posture(M, Q)
    assert deg(p.upper_arm_flexion[0]) == pytest.approx([15, 40, 60, 100])
    assert deg(p.upper_arm_abduction[0]) == pytest.approx([0, 0, 0, 0], abs=1e-9)
    assert _upper_arm_score(Q)[0].tolist() == [1, 2, 3, 5]     # bands 1, 2, 3, 4 (+1 raised past 90)


@pytest.mark.parametrize("trunk", [{}, TRUNK])
def test_arm_raised_forward_and_sideways(trunk):
    # 30 deg forward then 60 deg out: flexion 30 in the sagittal plane (band 2) +1 abducted = 3;
    # its elevation, 64 deg, would have been band 3 + 1 = 4.
    Q = q(q(**trunk), right_shoulder_flexion=30, right_shoulder_abduction=60)
    p = mannequin_posture(M, Q)
    assert deg(p.upper_arm_flexion[0, 0]) == pytest.approx(30)
    assert deg(p.upper_arm_abduction[0, 0]) == pytest.approx(60)
    assert deg(p.upper_arm_elevation[0, 0]) == pytest.approx(deg(math.acos(math.cos(math.radians(30)) * 0.5)))
    assert _upper_arm_score(Q)[0, 0] == 3
    # 60 forward, 30 out: band 3, +1 abducted.
    assert _upper_arm_score(q(q(**trunk), right_shoulder_flexion=60, right_shoulder_abduction=30))[0, 0] == 4


def test_arm_seen_end_on_and_raised_above_the_shoulder():
    # Within END_ON_FROM_LATERAL of the lateral axis the side view shows no flexion: 0. Raised
    # sideways above that, the arm's projection points up: the > 90 band (4), +1 abducted,
    # +1 raised shoulder.
    edge = 90 + deg(END_ON_FROM_LATERAL)
    Q = np.stack([q(right_shoulder_flexion=40, right_shoulder_abduction=85),
                  q(right_shoulder_abduction=edge - 1), q(right_shoulder_abduction=120)])
    p = mannequin_posture(M, Q)
    assert deg(p.upper_arm_flexion[0]) == pytest.approx([0, 0, 180], abs=1e-9)
    assert _upper_arm_score(Q)[0].tolist() == [2, 3, 6]


def test_angles_are_relative_to_the_trunk():
    # A flexed trunk carries the arm: relative to the trunk the arm still hangs.
    p = mannequin_posture(M, q(spine_flexion=30))
    assert deg(p.trunk_flexion[0]) == pytest.approx(30)
    assert deg(p.upper_arm_flexion[:, 0]) == pytest.approx([0, 0], abs=1e-9)
    p = mannequin_posture(M, q(spine_lateral_bend=20, spine_rotation=25, neck_flexion=-15, neck_lateral_bend=10,
                               neck_rotation=-30))
    assert deg(p.trunk_side_bend[0]) == pytest.approx(20)
    assert deg(p.trunk_twist[0]) == pytest.approx(25)
    assert deg([p.neck_flexion[0], p.neck_side_bend[0], p.neck_twist[0]]) == pytest.approx([-15, 10, -30])


def test_elbow_wrist_and_forearm():
    p = mannequin_posture(M, q(right_elbow_flexion=75, right_wrist_flexion=-30, right_wrist_deviation=12,
                               right_forearm_pronation=70, left_forearm_pronation=20))
    assert deg(p.lower_arm_flexion[0, 0]) == pytest.approx(75)
    assert deg(p.wrist_flexion[0, 0]) == pytest.approx(-30) and deg(p.wrist_deviation[0, 0]) == pytest.approx(12)
    assert p.wrist_twist_near_end[:, 0].tolist() == [True, False]   # 70 of 80 deg pronation; 20


def test_hand_across_the_midline():
    bent = q(right_elbow_flexion=90)
    p = mannequin_posture(M, np.stack([bent, q(bent, right_shoulder_rotation=70),
                                       q(bent, right_shoulder_rotation=-80)]))
    assert p.arm_across_midline[0].tolist() == [False, True, False]
    assert p.arm_out_to_side[0].tolist() == [False, False, True]   # external rotation: forearm out


def test_legs():
    p = mannequin_posture(M, np.stack([np.zeros(28), q(right_hip_flexion=40, right_knee_flexion=60)]))
    assert p.legs_supported.tolist() == [True, False]
    s = mannequin_posture(SEATED, SEATED.q_home)
    assert s.seated and s.legs_supported.all()
    # hands resting on the thighs: the elbows bent as the rest posture bends them, in RULA's
    # neutral lower-arm band (60-100 deg)
    elbows = SEATED.q_home[[JOINT_NAMES.index(f"{s}_elbow_flexion") for s in ("right", "left")]]
    assert deg(s.lower_arm_flexion[:, 0]) == pytest.approx(deg(elbows))
    assert np.all((deg(elbows) > 60) & (deg(elbows) < 100))


def test_vectorised_over_frames():
    rng = np.random.default_rng(0)
    Q = np.clip(rng.normal(scale=0.5, size=(20, 28)), M.tree.qlim[:, 0], M.tree.qlim[:, 1])
    batch = mannequin_posture(M, Q)
    for k in (0, 7, 19):
        one = mannequin_posture(M, Q[k])
        assert one.upper_arm_flexion[:, 0] == pytest.approx(batch.upper_arm_flexion[:, k])
        assert one.trunk_flexion[0] == pytest.approx(batch.trunk_flexion[k])
        assert one.arm_out_to_side[:, 0].tolist() == batch.arm_out_to_side[:, k].tolist()


def test_planar_rrr_as_a_sagittal_arm():
    p = planar_arm_posture(np.radians([[0, 0, 0], [-90, 0, 0], [30, 80, -20], [-120, 30, 10]]))
    assert deg(p.upper_arm_flexion[0]) == pytest.approx([90, 0, 120, -30])
    assert deg(p.lower_arm_flexion[0]) == pytest.approx([0, 0, 80, 30])
    assert deg(p.wrist_flexion[0]) == pytest.approx([0, 0, -20, 10])
    assert np.all(p.upper_arm_flexion[1] == 0) and p.legs_supported.all()
    assert p.shoulder_raised[0].tolist() == [False, False, True, False]


def test_bad_input():
    with pytest.raises(InputError, match="Q"):
        mannequin_posture(M, np.full(28, np.nan))
    with pytest.raises(InputError, match="Q"):
        mannequin_posture(M, np.zeros(27))
    with pytest.raises(InputError, match="mannequin"):
        mannequin_posture("M50", np.zeros(28))
    with pytest.raises(InputError, match="arm"):
        planar_arm_posture(np.zeros(3), arm="middle")
    with pytest.raises(InputError, match="Q"):
        planar_arm_posture([np.nan, 0, 0])


def test_planar_arm_may_be_a_side():
    Q = np.radians([[0, 0, 0], [30, 80, -20]])
    for arm in Side:
        by_member, by_name = planar_arm_posture(Q, arm=arm), planar_arm_posture(Q, arm=arm.value)
        for name in by_member.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(by_member, name), getattr(by_name, name))


@pytest.mark.parametrize("person", [M, SEATED], ids=["standing", "seated"])
def test_frames_handed_in_give_the_posture_and_sight_computed_alone(person):
    """The scoring computes a case's FK once and hands it on: the same angles, flags and
    visibility, bit for bit, as each function computing its own; frames of another shape are
    refused, naming the field."""
    rng = np.random.default_rng(2)
    lo, hi = person.tree.qlim.T
    Q = lo + rng.random((40, 28)) * (hi - lo)
    T = person.fk(Q)
    own, given = mannequin_posture(person, Q), mannequin_posture(person, Q, frames=T)
    for name in own.__dataclass_fields__:
        assert np.array_equal(getattr(own, name), getattr(given, name)), name
    target = point_target([0.6, 0.0, 1.0])
    a = model_object_visibility(person, Q, target, None)
    b = model_object_visibility(person, Q, target, None, frames=T)
    assert np.array_equal(a.per_frame, b.per_frame) and np.array_equal(a.occluded_body, b.occluded_body)
    with pytest.raises(InputError, match="frames"):
        mannequin_posture(person, Q, frames=T[:-1])
    with pytest.raises(InputError, match="frames"):
        model_object_visibility(person, Q, target, None, frames=T[..., :3, :])
