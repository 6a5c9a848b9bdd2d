"""The 28-DOF mannequin: structure, limits, geometry by construction, signs, masses, postures."""

import math
import pickle

import numpy as np
import pytest

from kinematics import InputError
from kinematics.model.anthropometry import DE_LEVA_MASS_PERCENT, DRILLIS_CONTINI, Anthropometry
from kinematics.model.body import Capsule, world_points
from kinematics.model.human import GROUPS, JOINT_NAMES, RANGE_OF_MOTION_DEG, mannequin

M50 = Anthropometry(1.755, 84.6, "male")      # ANSUR II median man (Gordon et al. 2014)
F50 = Anthropometry(1.626, 66.8, "female")    # ANSUR II median woman


@pytest.fixture(scope="module")
def man():
    return mannequin(M50, label="M50")


def position(model, q, effector):
    return model.effector(effector).position(model.fk(q))[0]


def joint_q(**angles_deg):
    q = np.zeros(28)
    for name, deg in angles_deg.items():
        q[JOINT_NAMES.index(name)] = math.radians(deg)
    return q


def test_structure(man):
    assert man.tree.n == 28 and man.tree.names == JOINT_NAMES
    assert sorted(i for g in GROUPS.values() for i in g) == list(range(28))
    assert len(man.body.parts) == 10
    assert set(man.body.parts) == {"head", "torso", "right_upper_arm", "left_upper_arm", "right_lower_arm",
                                   "left_lower_arm", "right_thigh", "left_thigh", "right_shank", "left_shank"}
    assert all(isinstance(s, Capsule) and s.radius > 0 for s in man.body.shapes)
    assert set(man.effectors) == {"right_hand", "left_hand", "eyes"}
    assert man.joints(["spine", "right_arm"]) == tuple(range(3)) + tuple(range(6, 13))
    assert man.label == "M50" and man.anthropometry is M50


def test_limits_come_from_the_range_of_motion_table(man):
    for j, name in enumerate(JOINT_NAMES):
        neg, pos = RANGE_OF_MOTION_DEG[name.removeprefix("right_").removeprefix("left_")]
        assert man.tree.qlim[j] == pytest.approx((-math.radians(neg), math.radians(pos)))
    for posture in ("standing", "seated"):
        m = man.with_posture(posture)
        assert m.tree.within_limits(m.q_home)[0]


def test_zero_posture_landmarks_are_drillis_contini(man):
    H = M50.stature_m
    T = man.fk(np.zeros(28))

    def origin(name):
        return T[0, JOINT_NAMES.index(name) + 1, :3, 3]

    r = DRILLIS_CONTINI
    assert origin("right_shoulder_flexion") == pytest.approx(
        [0, -r["shoulder_width"] * H / 2, r["shoulder_height"] * H])
    assert origin("left_elbow_flexion")[2] == pytest.approx((r["shoulder_height"] - r["upper_arm"]) * H)
    assert origin("right_wrist_flexion")[2] == pytest.approx(
        (r["shoulder_height"] - r["upper_arm"] - r["forearm"]) * H)
    assert origin("left_hip_flexion") == pytest.approx([0, r["hip_width"] * H / 2, r["hip_height"] * H])
    assert origin("right_knee_flexion")[2] == pytest.approx(r["knee_height"] * H)
    assert position(man, np.zeros(28), "eyes")[2] == pytest.approx(r["eye_height"] * H)
    sight = man.effector("eyes").world_direction(T)[0]
    assert math.degrees(math.asin(-sight[2])) == pytest.approx(15.0)   # MIL-STD-1472 normal line of sight
    top = max(s.world_segment(T)[1][0][2] + s.radius for s in man.body.shapes if s.part == "head")
    assert top == pytest.approx(H)


def test_measured_lengths_override_drillis_contini():
    m = mannequin(Anthropometry(1.755, 84.6, "male", lengths={"upper_arm": 0.40}))
    T = m.fk(np.zeros(28))
    shoulder = T[0, JOINT_NAMES.index("right_shoulder_flexion") + 1, :3, 3]
    elbow = T[0, JOINT_NAMES.index("right_elbow_flexion") + 1, :3, 3]
    assert np.linalg.norm(shoulder - elbow) == pytest.approx(0.40)


def test_anatomical_signs(man):
    L = M50.length
    hand0 = position(man, np.zeros(28), "right_hand")
    reach = L("upper_arm") + L("forearm") + 0.4 * L("hand")
    shoulder_z = L("shoulder_height")
    # shoulder flexion 90: the hand straight ahead at shoulder height
    assert position(man, joint_q(right_shoulder_flexion=90), "right_hand") == pytest.approx(
        [reach, hand0[1], shoulder_z])
    # abduction 90: each hand out to its own side
    right = position(man, joint_q(right_shoulder_abduction=90), "right_hand")
    left = position(man, joint_q(left_shoulder_abduction=90), "left_hand")
    assert right[1] == pytest.approx(hand0[1] - reach) and right[2] == pytest.approx(shoulder_z)
    assert left[1] == pytest.approx(-hand0[1] + reach)
    # elbow flexion 90: forearm forward; internal rotation then swings the hand to the midline
    bent = position(man, joint_q(right_elbow_flexion=90), "right_hand")
    assert bent[0] > 0.3 and bent[2] == pytest.approx(shoulder_z - L("upper_arm"))
    inward = position(man, joint_q(right_elbow_flexion=90, right_shoulder_rotation=45), "right_hand")
    assert inward[1] > bent[1] + 0.1
    # wrist flexion with the neutral forearm: the hand goes medially (toward the palm)
    assert position(man, joint_q(right_wrist_flexion=60), "right_hand")[1] > hand0[1] + 0.05
    assert position(man, joint_q(left_wrist_flexion=60), "left_hand")[1] < -hand0[1] - 0.05
    # radial deviation: toward the thumb, which points forward
    assert position(man, joint_q(right_wrist_deviation=20), "right_hand")[0] > 0.02
    # spine: flexion forward and down, lateral bend to the left, rotation turns the gaze left
    eyes0 = position(man, np.zeros(28), "eyes")
    flexed = position(man, joint_q(spine_flexion=45), "eyes")
    assert flexed[0] > eyes0[0] + 0.3 and flexed[2] < eyes0[2] - 0.1
    assert position(man, joint_q(spine_lateral_bend=30), "eyes")[1] > 0.3
    T = man.fk(joint_q(spine_rotation=45, neck_rotation=45))
    assert man.effector("eyes").world_direction(T)[0, :2] == pytest.approx([0.0, math.cos(math.radians(15))],
                                                                           abs=1e-12)
    # neck flexion lowers the gaze
    T = man.fk(joint_q(neck_flexion=30))
    assert man.effector("eyes").world_direction(T)[0, 2] == pytest.approx(-math.sin(math.radians(45)))
    # legs: hip flexion lifts the knee forward, knee flexion takes the ankle back
    T = man.fk(joint_q(right_hip_flexion=90))
    assert T[0, JOINT_NAMES.index("right_knee_flexion") + 1, 0, 3] == pytest.approx(L("thigh"))
    T = man.fk(joint_q(left_knee_flexion=90))
    shank = man.body.shape("left_shank")
    assert shank.world_segment(T)[1][0][0] == pytest.approx(-L("shank"))


def test_segment_masses_follow_de_leva(man):
    total = sum(s.mass_kg for s in man.segments)
    for sex in (0, 1):   # de Leva's percentages add up to 100 +- rounding
        assert sum(v[sex] for k, v in DE_LEVA_MASS_PERCENT.items()
                   if k in ("head", "trunk")) + 2 * sum(v[sex] for k, v in DE_LEVA_MASS_PERCENT.items()
                                                         if k not in ("head", "trunk")) == pytest.approx(100, abs=0.02)
    assert total == pytest.approx(M50.mass_kg, rel=2e-4)
    # Whole-body centre of mass standing: about 55-57% of stature (Winter 2009, ch. 4; Drillis &
    # Contini 1966).
    T = man.fk(np.zeros(28))
    com = sum(s.mass_kg * s.world_com(T)[0] for s in man.segments) / total
    assert 0.54 < com[2] / M50.stature_m < 0.58
    assert abs(com[1]) < 1e-12


def test_seated_posture():
    m = mannequin(M50, posture="seated")
    T = m.fk(m.q_home)
    for side in ("right", "left"):
        thigh = m.body.shape(f"{side}_thigh").world_segment(T)
        assert thigh[0][0][2] == pytest.approx(thigh[1][0][2])             # thighs horizontal
        shank = m.body.shape(f"{side}_shank").world_segment(T)
        assert shank[1][0][2] == pytest.approx(M50.length("ankle_height"))  # feet on the floor
    assert m.seat_height == pytest.approx(M50.length("ankle_height") + M50.length("shank") - M50.radius("thigh"))
    assert m.posture == "seated" and m.with_posture("standing").posture == "standing"


def _segment_distance(a0, a1, b0, b1, samples=60):
    s = np.linspace(0, 1, samples)
    A = a0 + s[:, None] * (a1 - a0)
    B = b0 + s[:, None] * (b1 - b0)
    return np.linalg.norm(A[:, None] - B[None, :], axis=2).min()


@pytest.mark.parametrize("person", [Anthropometry(1.525, 52.0, "female"), Anthropometry(1.870, 110.0, "male")])
@pytest.mark.parametrize("posture", ["standing", "seated"])
def test_rest_postures_have_no_self_contact(person, posture):
    m = mannequin(person, posture=posture)
    T = m.fk(m.q_home)
    shapes = m.body.shapes
    for i, k in m.body.self_collision_pairs():
        a, b = shapes[i].world_segment(T), shapes[k].world_segment(T)
        gap = _segment_distance(a[0][0], a[1][0], b[0][0], b[1][0]) - shapes[i].radius - shapes[k].radius
        assert gap > 0, (shapes[i].name, shapes[k].name, gap)


def test_scales_with_stature():
    small, tall = mannequin(Anthropometry(1.5, 60, "male")), mannequin(Anthropometry(1.8, 60 * 1.2**3, "male"))
    Ts, Tt = small.fk(np.zeros(28)), tall.fk(np.zeros(28))
    assert Tt[0, :, :3, 3] == pytest.approx(1.2 * Ts[0, :, :3, 3])
    assert [s.radius for s in tall.body.shapes] == pytest.approx([1.2 * s.radius for s in small.body.shapes])


def test_placed_and_pickled(man):
    moved = man.placed(x=1.0, y=-0.5, yaw=math.pi / 2)
    home = position(man, man.q_home, "right_hand")
    there = position(moved, man.q_home, "right_hand")
    assert there == pytest.approx([1.0 - home[1], -0.5 + home[0], home[2]])
    clone = pickle.loads(pickle.dumps(moved))
    assert np.array_equal(clone.fk(man.q_home), moved.fk(man.q_home))
    assert clone.label == "M50"


def test_bad_input(man):
    with pytest.raises(InputError, match="posture"):
        mannequin(M50, posture="kneeling")
    with pytest.raises(InputError, match="anthropometry"):
        mannequin({"stature_m": 1.7})
    with pytest.raises(InputError, match="effector"):
        man.effector("nose")
    with pytest.raises(InputError, match="joint group"):
        man.joints("tail")
    with pytest.raises(InputError, match="yaw"):
        man.placed(yaw=float("nan"))
    with pytest.raises(InputError, match="Q"):
        man.fk(np.zeros(27))


def test_world_points_are_each_points_own_product_bitwise(man):
    """The scoring places every segment's centre of mass and every capsule's ends in one call;
    each must round as the point placed alone (the breakdowns stay the same bits)."""
    rng = np.random.default_rng(3)
    lo, hi = man.tree.qlim.T
    T = man.fk(lo + rng.random((97, man.tree.n)) * (hi - lo))
    segs = man.segments
    com = world_points(T, np.array([s.frame for s in segs]), np.array([s.com for s in segs]))
    assert np.array_equal(com, np.stack([s.world_com(T) for s in segs], axis=1))
    caps = [s for s in man.body.shapes if isinstance(s, Capsule)]
    ends = world_points(T, np.array([c.frame for c in caps]), np.array([c.p1 for c in caps]))
    assert np.array_equal(ends, np.stack([c.world_segment(T)[1] for c in caps], axis=1))
