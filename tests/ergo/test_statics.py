"""Joint statics: moments of gravity and a held load, checked by hand; strengths; bad input."""

import math

import numpy as np
import pytest

from ergo.statics import STATIC_JOINTS, G, joint_strength, joint_torques, planar_joint_torques
from kinematics import InputError
from kinematics.model import JOINT_NAMES, Anthropometry, Side, mannequin, planar_robot

M50 = Anthropometry(1.755, 84.6, "male")      # ANSUR II median man (Gordon et al. 2014)
F50 = Anthropometry(1.626, 66.8, "female")    # ANSUR II median woman


@pytest.fixture(scope="module")
def man():
    return mannequin(M50, label="M50")


@pytest.fixture(scope="module")
def woman():
    return mannequin(F50, label="F50")


def q_of(**deg):
    q = np.zeros(28)
    for name, d in deg.items():
        q[JOINT_NAMES.index(name)] = math.radians(d)
    return q


def arm_levers(a: Anthropometry):
    """By hand: masses and shoulder-to-centre-of-mass distances of upper arm, forearm, hand."""
    Lu, Lf, Lh = a.length("upper_arm"), a.length("forearm"), a.length("hand")
    palm = 0.60 * Lh   # wrist to third metacarpal head, kinematics.model.human.PALM_FRACTION
    r = [a.com_fraction("upper_arm") * Lu, Lu + a.com_fraction("forearm") * Lf,
         Lu + Lf + a.com_fraction("hand") * palm]
    m = [a.segment_mass(s) for s in ("upper_arm", "forearm", "hand")]
    return np.array(m), np.array(r), Lu, Lf, Lh


@pytest.mark.parametrize("who", [M50, F50])
def test_horizontal_arm_shoulder_and_elbow_torque_by_hand(who):
    model = mannequin(who)
    m, r, Lu, Lf, Lh = arm_levers(who)
    t = joint_torques(model, q_of(right_shoulder_flexion=90))
    i_s, i_e = t.names.index("right_shoulder"), t.names.index("right_elbow")
    assert t.magnitude[0, i_s] == pytest.approx(9.81 * np.sum(m * r), rel=1e-9)
    assert t.magnitude[0, i_e] == pytest.approx(9.81 * np.sum(m[1:] * (r[1:] - Lu)), rel=1e-9)
    # Gravity lowers a forward arm: the moment about the flexion axis is negative (extending).
    assert t.axial[0, i_s] == pytest.approx(-t.magnitude[0, i_s])
    # A load at the hand adds load * g * (shoulder-to-grip distance); grip 0.40 hand length.
    grip = Lu + Lf + 0.40 * Lh
    t5 = joint_torques(model, q_of(right_shoulder_flexion=90), load_kg=5.0)
    assert t5.magnitude[0, i_s] - t.magnitude[0, i_s] == pytest.approx(5.0 * 9.81 * grip, rel=1e-9)
    assert t5.magnitude[0, i_e] - t.magnitude[0, i_e] == pytest.approx(5.0 * 9.81 * (grip - Lu), rel=1e-9)
    # The other arm is unaffected.
    assert t5.magnitude[0, t.names.index("left_shoulder")] == pytest.approx(0.0, abs=1e-9)


def test_hanging_arm_has_no_shoulder_torque(man):
    t = joint_torques(man, np.zeros((1, 28)), load_kg=3.0)
    for j in ("right_shoulder", "left_shoulder", "right_elbow", "left_elbow", "neck"):
        assert t.magnitude[0, t.names.index(j)] == pytest.approx(0.0, abs=1e-9)


def test_forearm_forward_elbow_torque(man):
    m, r, Lu, Lf, Lh = arm_levers(M50)
    t = joint_torques(man, q_of(right_elbow_flexion=90), load_kg=2.0)
    expected = 9.81 * (np.sum(m[1:] * (r[1:] - Lu)) + 2.0 * (Lf + 0.40 * Lh))
    assert t.magnitude[0, t.names.index("right_elbow")] == pytest.approx(expected, rel=1e-9)


def test_trunk_and_neck_torque_grow_with_flexion(man):
    angles = np.radians(np.linspace(0, 80, 9))
    Q = np.zeros((9, 28))
    Q[:, JOINT_NAMES.index("spine_flexion")] = angles
    trunk = joint_torques(man, Q).magnitude[:, 4]
    assert trunk[0] == pytest.approx(0.0, abs=1e-9) and np.all(np.diff(trunk) > 0)
    Q = np.zeros((5, 28))
    Q[:, JOINT_NAMES.index("neck_flexion")] = np.radians(np.linspace(0, 45, 5))
    t = joint_torques(man, Q)
    neck = t.magnitude[:, 5]
    assert np.all(np.diff(neck) > 0) and np.all(t.axial[1:, 5] > 0)
    # Head weight times the horizontal lever of its centre of mass above the neck joint.
    head = next(s for s in man.segments if s.name == "head")
    T = man.fk(Q)
    lever = np.linalg.norm((head.world_com(T) - T[:, 4, :3, 3])[:, :2], axis=1)
    assert neck == pytest.approx(head.mass_kg * 9.81 * lever, rel=1e-9)


def test_torques_vectorised_over_postures(man):
    rng = np.random.default_rng(3)
    Q = rng.uniform(-0.5, 0.5, size=(7, 28))
    batch = joint_torques(man, Q, load_kg=1.0)
    assert batch.magnitude.shape == (7, 6) and batch.moment.shape == (7, 6, 3)
    for i in range(7):
        one = joint_torques(man, Q[i], load_kg=1.0)
        np.testing.assert_allclose(one.moment[0], batch.moment[i], atol=1e-12)


def test_arm_weight_share_of_shoulder_strength(man, woman):
    # Holding the unloaded arm at 90 deg flexion uses 22-25% of men's and 34% of women's shoulder
    # flexor strength ("Isometric strength in flexors, abductors, and external rotators of the
    # shoulder", muscular utilization ratio, abstract). Our Harbo-based strengths give 20% / 21%:
    # within a factor 1.7 of the published shares.
    for model, published in ((man, 0.235), (woman, 0.34)):
        t = joint_torques(model, q_of(right_shoulder_flexion=90)).magnitude[0, 0]
        s = joint_strength("right_shoulder", model.anthropometry).resist_extending_nm
        assert published / 1.7 < t / s < published * 1.7


def test_strength_values_and_sex():
    m = {j: joint_strength(j, M50) for j in STATIC_JOINTS}
    f = {j: joint_strength(j, F50) for j in STATIC_JOINTS}
    assert m["right_shoulder"].resist_flexing_nm == pytest.approx(-30.8 - 0.24 * 30 + 36 * 1.755 + 0.49 * 84.6)
    assert f["right_elbow"].resist_flexing_nm == pytest.approx(6.9 - 0.13 * 30 + 9 * 1.626 + 0.18 * 66.8)
    assert m["neck"].resist_flexing_nm == 51.0 and m["neck"].resist_extending_nm == 30.0
    assert f["neck"].resist_flexing_nm == pytest.approx(40.8)
    for j in STATIC_JOINTS:
        assert f[j].resist_flexing_nm < m[j].resist_flexing_nm
    assert joint_strength("trunk", M50, age_years=60).resist_flexing_nm == 225.0
    assert joint_strength("right_elbow", M50, age_years=60).resist_flexing_nm < m["right_elbow"].resist_flexing_nm


def test_the_hand_may_be_a_side(man):
    q = q_of(left_shoulder_flexion=90)
    by_name = joint_torques(man, q, load_kg=2.0, hand="left")
    by_member = joint_torques(man, q, load_kg=2.0, hand=Side.LEFT)
    np.testing.assert_array_equal(by_name.moment, by_member.moment)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call", [
    lambda: joint_strength("wrist", M50),
    lambda: joint_strength("trunk", M50, age_years=95),
])
def test_bad_input_raises(call):
    with pytest.raises(InputError):
        call()


def test_bad_input_statics(man):
    with pytest.raises(InputError, match="load_kg"):
        joint_torques(man, np.zeros(28), load_kg=-1.0)
    with pytest.raises(InputError, match="hand"):
        joint_torques(man, np.zeros(28), hand="middle")
    with pytest.raises(InputError):
        joint_torques(man, np.full(28, np.nan))
    with pytest.raises(InputError, match="link_mass_kg"):
        planar_joint_torques(planar_robot((0.2, 0.2)), np.zeros(2), -1.0)


def _numpy_torques(model, Q, load_kg, hand):
    """The moments as the former numpy loop computed them: each joint, each item in order,
    np.cross of (point - centre) with the force; the compiled kernel must give the same bits."""
    T = model.fk(Q)
    gv = np.array([0.0, 0.0, -G])
    items = [(s.frame, s.world_com(T), s.mass_kg * gv) for s in model.segments]
    if load_kg > 0:
        e = model.effector(f"{hand}_hand")
        items.append((e.frame, e.position(T), load_kg * gv))
    M = np.zeros((len(Q), len(STATIC_JOINTS), 3))
    axial = np.zeros((len(Q), len(STATIC_JOINTS)))
    for c, name in enumerate(STATIC_JOINTS.values()):
        jf = model.tree.index(name) + 1
        for frame, point, force in items:
            if model.tree.ancestors[frame, jf - 1]:
                M[:, c] += np.cross(point - T[:, jf, :3, 3], force)
        axial[:, c] = np.einsum("ni,ni->n", M[:, c], T[:, jf, :3, 2])
    return M, axial


@pytest.mark.parametrize("load_kg, hand", [(0.0, "right"), (2.5, "right"), (1.0, "left")])
def test_compiled_moments_are_the_numpy_loops(man, woman, load_kg, hand):
    # A kernel against its numpy reference: within 1e-12 N.m (moments of ~1-100 N.m summed in
    # another order may round differently on another CPU), never bitwise.
    rng = np.random.default_rng(7)
    for model in (man, woman):
        lo, hi = model.tree.qlim.T
        Q = lo + rng.random((150, model.tree.n)) * (hi - lo)
        M, axial = _numpy_torques(model, Q, load_kg, hand)
        tq = joint_torques(model, Q, load_kg=load_kg, hand=hand)
        np.testing.assert_allclose(tq.moment, M, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(tq.axial, axial, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(tq.magnitude, np.linalg.norm(M, axis=-1), rtol=0.0, atol=1e-12)
        # the frames handed in by a caller that has them give the same moments
        same = joint_torques(model, Q, load_kg=load_kg, hand=hand, frames=model.fk(Q))
        assert np.array_equal(same.moment, tq.moment)      # the same kernel twice: bitwise


def test_frames_of_another_shape_are_refused(man):
    with pytest.raises(InputError, match="frames"):
        joint_torques(man, np.zeros((3, 28)), frames=man.fk(np.zeros((2, 28))))
