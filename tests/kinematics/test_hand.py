"""The hand: sized from ANSUR II, a flat shape of three capsules, and the grip centre's standoff
from a surface it touches (kinematics.model.hand, Scene.add_contact)."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from kinematics import InputError
from kinematics.model import Population
from kinematics.model.anthropometry import HAND_RATIO, Anthropometry
from kinematics.model.hand import CONTACT_GAP, GRIP_FRACTION, grip_standoff, hand_clearance
from kinematics.model.human import JOINT_NAMES
from kinematics.scene import CollisionChecker, Scene

ANSUR_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ansur2"
FILES = {"female": "ANSUR_II_FEMALE_Public.csv", "male": "ANSUR_II_MALE_Public.csv"}
PEOPLE = list(Population.ansur_percentiles(["F5", "M95"], posture="standing"))


def _columns(sex: str) -> dict:
    with open(ANSUR_DIR / FILES[sex], encoding="latin-1", newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in ("stature", "handbreadth", "handcircumference")}


@pytest.mark.skipif(not (ANSUR_DIR / FILES["male"]).is_file(), reason=f"raw ANSUR II files not found in {ANSUR_DIR}")
@pytest.mark.parametrize("sex", ["female", "male"])
def test_hand_ratios_are_the_survey_medians(sex):
    c = _columns(sex)
    thickness = (c["handcircumference"] - 2 * c["handbreadth"]) / (math.pi - 2)     # the stadium's
    i = ("female", "male").index(sex)
    assert HAND_RATIO["hand_breadth"][i] == pytest.approx(np.median(c["handbreadth"] / c["stature"]), abs=5e-5)
    assert HAND_RATIO["hand_thickness"][i] == pytest.approx(np.median(thickness / c["stature"]), abs=5e-5)


def test_a_stadium_of_the_thickness_has_the_measured_circumference():
    # the thickness formula inverted: perimeter of a B x t stadium, 88 x 31.5 mm (the median man)
    breadth, circumference = 88.0, 212.0
    t = (circumference - 2 * breadth) / (math.pi - 2)
    assert 2 * (breadth - t) + math.pi * t == pytest.approx(circumference)
    assert 25 < t < 35        # a real hand's metacarpal thickness, not the 11 cm of a forearm capsule


@pytest.mark.parametrize("person", PEOPLE, ids=lambda m: m.label)
def test_the_hand_is_a_plate_of_the_persons_breadth_and_thickness(person):
    a = person.anthropometry
    T = person.fk(person.q_home[None])[0]
    capsules = [person.body.shape(f"right_hand{s}") for s in ("_radial", "", "_ulnar")]
    ends = [[(T[c.frame] @ np.r_[p, 1.0])[:3] for p in (c.p0, c.p1)] for c in capsules]
    t, breadth = a.length("hand_thickness"), a.length("hand_breadth")
    assert all(c.radius == pytest.approx(t / 2) for c in capsules)
    across = np.linalg.norm(ends[0][0] - ends[2][0])
    assert across + t == pytest.approx(breadth)                      # outer sides span the breadth
    wrist = T[person.tree.index("right_wrist_flexion") + 1, :3, 3]
    for p0, p1 in ends:
        assert np.linalg.norm(p1 - p0) + t / 2 == pytest.approx(a.length("hand"))   # tips at the fingertip
    assert ends[1][0] == pytest.approx(wrist)
    # the hand is thinner than the forearm, and sized by the person
    assert t / 2 < a.radius("lower_arm") / 2
    grip = person.effector("right_hand").position(T[None])[0]
    assert np.linalg.norm(grip - wrist) == pytest.approx(GRIP_FRACTION * a.length("hand"))


def test_a_measured_hand_replaces_the_ratio():
    a = Anthropometry(1.75, 80.0, "male", lengths={"hand_breadth": 0.095, "hand_thickness": 0.03})
    assert a.length("hand_breadth") == 0.095 and hand_clearance(a) == 0.015
    assert Anthropometry(1.75, 80.0, "male").length("hand_thickness") == pytest.approx(0.0177 * 1.75)
    with pytest.raises(InputError, match="hand_thickness"):
        Anthropometry(1.75, 80.0, "male", lengths={"hand_thickness": -0.01})


def test_the_palm_flat_on_a_surface_clears_it_and_the_fingers_do_not():
    m = PEOPLE[1]
    q = m.q_home.copy()
    q[JOINT_NAMES.index("right_shoulder_flexion")] = math.radians(90)          # the arm straight ahead
    q[JOINT_NAMES.index("right_forearm_pronation")] = math.radians(80)         # palm down: pronated 80
    q[JOINT_NAMES.index("right_shoulder_rotation")] = math.radians(10)         # and 10 more at the shoulder
    T = m.fk(q[None])
    tips = [(T[0, c.frame] @ np.r_[c.p1, 1.0])[2] for c in (m.body.shape(n) for n in
                                                          ("right_hand_radial", "right_hand", "right_hand_ulnar"))]
    assert np.ptp(tips) < 1e-9                                                 # flat: the plate level
    grip = m.effector("right_hand").position(T)[0]
    wrist = T[0, m.tree.index("right_wrist_flexion") + 1, :3, 3]
    below = grip[2] - grip_standoff(m.anthropometry, "palm")                   # a pad's top, the palm on it
    length = m.anthropometry.length("hand")

    def pad(top: float) -> Scene:          # under the hand only, from 1 cm past the wrist: not the forearm
        return Scene("pad").add_box("pad", (length, 0.3, 0.02), _at(wrist[0] + 0.01 + length / 2, grip[1], top - 0.01))

    assert not CollisionChecker(pad(below), m.body).check(T).in_collision[0]
    # 2 mm into the gap and the palm is in it; edge-on (no pronation) the hand reaches far lower
    assert CollisionChecker(pad(below + CONTACT_GAP + 2e-3), m.body).check(T).in_collision[0]
    table = pad(below)
    edge_on = q.copy()
    edge_on[JOINT_NAMES.index("right_forearm_pronation")] = 0.0
    edge_on[JOINT_NAMES.index("right_shoulder_rotation")] = 0.0
    assert CollisionChecker(table, m.body).check(m.fk(edge_on[None])).in_collision[0]


def _at(x: float, y: float, z: float) -> np.ndarray:
    P = np.eye(4)
    P[:3, 3] = x, y, z
    return P


def test_the_standoff_is_the_persons_own():
    f5, m95 = (p.anthropometry for p in PEOPLE)
    assert grip_standoff(f5, "palm") == pytest.approx(f5.length("hand_thickness") / 2 + CONTACT_GAP)
    assert grip_standoff(m95, "palm") > grip_standoff(f5, "palm")
    assert grip_standoff(m95, "fingertip") == pytest.approx((1 - GRIP_FRACTION) * m95.length("hand") + CONTACT_GAP)
    with pytest.raises(InputError, match="touch"):
        grip_standoff(m95, "knuckle")


@pytest.mark.parametrize("kwargs, field", [
    ({"normal": (0.0, 0.0, 0.0)}, "normal"),
    ({"normal": (0.0, float("nan"), 1.0)}, "normal"),
    ({"touch": "elbow"}, "touch"),
])
def test_a_bad_contact_names_its_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        Scene("s").add_contact("keys", (0.5, 0.0, 0.7), **kwargs)


def test_a_contact_keeps_its_point_and_unit_normal():
    t = Scene("s").add_contact("screen", (0.6, 0.0, 1.1), (-2.0, 0.0, 0.0), touch="fingertip").target("screen")
    assert t.position.tolist() == [0.6, 0.0, 1.1] and t.contact.normal.tolist() == [-1.0, 0.0, 0.0]
    assert t.contact.touch == "fingertip" and t.rotation is None
