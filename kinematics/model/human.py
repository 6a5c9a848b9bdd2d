"""The 28-DOF virtual human of Ma, Ma, Chablat & Bennis, in modified DH form.

Joints (index: name), all revolute, each turning about an anatomical axis:

* spine 0-2: ``spine_flexion`` (forward +), ``spine_lateral_bend`` (left +), ``spine_rotation`` (left +)
* neck 3-5: ``neck_flexion``, ``neck_lateral_bend``, ``neck_rotation`` (same signs, relative to the trunk)
* each arm 7 (right 6-12, left 13-19): ``shoulder_flexion``, ``shoulder_abduction``,
  ``shoulder_rotation`` (internal +), ``elbow_flexion``, ``forearm_pronation`` (from the neutral,
  thumb-forward forearm), ``wrist_flexion`` (palmar +), ``wrist_deviation`` (radial +)
* each leg 4 (right 20-23, left 24-27): ``hip_flexion``, ``hip_abduction``, ``hip_rotation`` (internal +),
  ``knee_flexion``

The zero posture stands upright, looking ahead, arms hanging with palms facing the thighs. World
axes: x forward, y to the mannequin's left, z up; the base frame is the mid-point of the hip joints.
Each spherical joint is a flexion -> abduction -> rotation Euler sequence on one centre.

The frames are written as anatomical poses (centre, axis) in the zero posture and converted to
MDH parameters with :meth:`MDHJoint.from_transform`, so the table is exact by construction.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from kinematics.errors import check_choice, check_finite_number, fail, frozen_array
from kinematics.frozen import FrozenMap
from kinematics.model.anthropometry import Anthropometry
from kinematics.model.body import ArticulatedModel, Body, Capsule, Effector, Segment
from kinematics.model.hand import GRIP_FRACTION, PALM_FRACTION, hand_capsules
from kinematics.model.mdh import KinematicTree, MDHJoint

POSTURES = ("standing", "seated")


class Side(enum.Enum):
    """A side of the body. The mannequin's y axis points to its left."""

    RIGHT = "right"
    LEFT = "left"

    @property
    def sign(self) -> float:
        """-1 for the right side, +1 for the left: the sign of y on that side."""
        return -1.0 if self is Side.RIGHT else 1.0

    @classmethod
    def parse(cls, field: str, value: Side | str) -> Side:
        """A Side from a Side or its name ("right", "left"); anything else is an InputError."""
        if isinstance(value, Side):
            return value
        return cls(check_choice(field, value, [s.value for s in cls]))

GROUPS = FrozenMap({
    "spine": (0, 1, 2),
    "neck": (3, 4, 5),
    "right_arm": tuple(range(6, 13)),
    "left_arm": tuple(range(13, 20)),
    "right_leg": tuple(range(20, 24)),
    "left_leg": tuple(range(24, 28)),
})

ARM_JOINTS = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
              "forearm_pronation", "wrist_flexion", "wrist_deviation")
LEG_JOINTS = ("hip_flexion", "hip_abduction", "hip_rotation", "knee_flexion")
JOINT_NAMES = (("spine_flexion", "spine_lateral_bend", "spine_rotation",
                "neck_flexion", "neck_lateral_bend", "neck_rotation")
               + tuple(f"right_{j}" for j in ARM_JOINTS) + tuple(f"left_{j}" for j in ARM_JOINTS)
               + tuple(f"right_{j}" for j in LEG_JOINTS) + tuple(f"left_{j}" for j in LEG_JOINTS))

_d = math.radians
# Range of motion [deg] as (negative direction, positive direction), from the AAOS values
# (Greene & Heckman 1994, "The Clinical Measurement of Joint Motion", AAOS) as tabulated in
# Norkin C.C. & White D.J., "Measurement of Joint Motion: A Guide to Goniometry", 5th ed., 2016.
RANGE_OF_MOTION_DEG = FrozenMap({
    "spine_flexion": (25, 80),         # thoracolumbar extension 25, flexion 80
    "spine_lateral_bend": (35, 35),    # thoracolumbar lateral flexion 35
    "spine_rotation": (45, 45),        # thoracolumbar rotation 45
    "neck_flexion": (45, 45),          # cervical extension 45, flexion 45
    "neck_lateral_bend": (45, 45),     # cervical lateral flexion 45
    "neck_rotation": (60, 60),         # cervical rotation 60
    "shoulder_flexion": (60, 180),     # extension 60, flexion 180
    # abduction 180; adduction across the body with flexion 30-45 (Kapandji, The Physiology of
    # the Joints, vol. 1): 45 taken so a hand can cross the midline.
    "shoulder_abduction": (45, 180),
    "shoulder_rotation": (90, 70),     # external 90, internal 70
    "elbow_flexion": (0, 150),         # flexion 150
    "forearm_pronation": (80, 80),     # supination 80, pronation 80
    "wrist_flexion": (70, 80),         # extension 70, flexion 80
    "wrist_deviation": (30, 20),       # ulnar 30, radial 20
    "hip_flexion": (30, 120),          # extension 30, flexion 120
    "hip_abduction": (30, 45),         # adduction 30, abduction 45
    "hip_rotation": (45, 45),          # external 45, internal 45
    "knee_flexion": (0, 135),          # flexion 135
})

# Modelling choices (not published ratios), as fractions of stature:
LUMBAR_ABOVE_HIP = 0.035   # the spine's pivot (about L5/S1) above the hip-joint line
EYE_FORWARD = 0.046        # the eyes ahead of the neck's axis
HEAD_FORWARD = 0.020       # the head capsule's axis ahead of the neck's axis
# Normal line of sight 15 deg below the horizontal (MIL-STD-1472H, 2020, 5.2.1.1; Grandjean 1988).
LINE_OF_SIGHT_DOWN_DEG = 15.0
# The rest postures (``q_home``) leave this gap between the resting hand and the thigh [m]
# (modelling choice: just above, so the start is collision-free against the body's own capsules).
REST_GAP = 0.01


def joint_limits(name: str) -> tuple[float, float]:
    """Limits [rad] of a joint (side prefix allowed), from ``RANGE_OF_MOTION_DEG``."""
    base = name.removeprefix("right_").removeprefix("left_")
    neg, pos = RANGE_OF_MOTION_DEG[base]
    return (-_d(neg), _d(pos))


@dataclass(frozen=True, eq=False)
class Mannequin(ArticulatedModel):
    """A 28-DOF virtual human of given anthropometry in a base posture.

    Attributes (besides those of ArticulatedModel)
    ----------------------------------------------
    anthropometry : Anthropometry
    posture : {"standing", "seated"}
    seat_height : float, height of the seat surface when seated, else 0 [m]
    """

    anthropometry: Anthropometry = None  # type: ignore[assignment]
    posture: str = "standing"
    seat_height: float = 0.0

    def with_posture(self, posture: str) -> Mannequin:
        """The same person in another base posture."""
        return mannequin(self.anthropometry, label=self.label, posture=posture)

    def placed(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> Mannequin:
        """The same mannequin moved on the floor: at (x, y) [m], turned by ``yaw`` [rad] about z."""
        x = check_finite_number("x", x)
        y = check_finite_number("y", y)
        yaw = check_finite_number("yaw", yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        move = np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        return replace(self, tree=self.tree.with_base(move @ self.tree.base))


def _frame(origin, z, x_hint) -> np.ndarray:
    """A frame at ``origin`` whose z is ``z`` and whose x is ``x_hint`` made orthogonal to z."""
    z = np.asarray(z, float) / np.linalg.norm(z)
    x = np.asarray(x_hint, float)
    x = x - z * (x @ z)
    if np.linalg.norm(x) < 1e-9:  # hint parallel to the axis: any perpendicular will do
        x = np.cross(z, [0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    F = np.eye(4)
    F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = x, np.cross(z, x), z, origin
    return F


def mannequin(anthropometry: Anthropometry, *, label: str | None = None,
              posture: str = "standing") -> Mannequin:
    """Build the 28-DOF mannequin of one person.

    Parameters
    ----------
    anthropometry : Anthropometry
        Stature, mass, sex and any measured lengths.
    label : str, optional
        A short name (e.g. "F5"); defaults to the anthropometry's description.
    posture : {"standing", "seated"}
        Standing: feet on the floor, legs straight, arms hanging at the sides. Seated: hips and
        knees at 90 deg, thighs horizontal on a seat at popliteal height, feet on the floor,
        hands resting on the thighs (:func:`rest_arm_angles`).

    Returns
    -------
    Mannequin
        ``tree`` (28 joints), ``body`` (10 parts: head, torso, upper arms, lower arms, each a
        forearm and a flat hand of three capsules (``kinematics.model.hand``), thighs,
        shanks), ``effectors`` (``right_hand``, ``left_hand`` at the grip centre, ``eyes`` with
        a line of sight), ``groups``, ``q_home`` (the rest posture), ``segments``
        (de Leva masses and centres of mass).
    """
    if not isinstance(anthropometry, Anthropometry):
        raise fail("anthropometry", anthropometry, "expected an Anthropometry")
    check_choice("posture", posture, POSTURES)
    a = anthropometry
    H = a.stature_m
    L = a.length
    label = a.describe() if label is None else str(label)

    # --- landmarks in the zero posture, base frame (mid-hip) coordinates [m]
    hip_z = 0.0
    hip_above_floor = L("ankle_height") + L("shank") + L("thigh")

    def up(height: float) -> float:
        """A height above the floor as a base z."""
        return height - hip_above_floor

    lumbar = np.array([0.0, 0.0, LUMBAR_ABOVE_HIP * H])
    neck = np.array([0.0, 0.0, up(L("chin_height"))])
    vertex = np.array([0.0, 0.0, up(H)])
    eyes = np.array([EYE_FORWARD * H, 0.0, up(L("eye_height"))])
    shoulder_z = up(L("shoulder_height"))

    joints: list[MDHJoint] = []
    frames: list[np.ndarray] = []   # zero-posture frame of each joint, base coordinates

    def add(name, parent, origin, axis, x_hint=(0.0, 0.0, -1.0)):
        F = _frame(origin, axis, x_hint)
        P = np.eye(4) if parent < 0 else frames[parent]
        joints.append(MDHJoint.from_transform(np.linalg.inv(P) @ F, qlim=joint_limits(name),
                                              parent=parent, name=name))
        frames.append(F)
        return len(joints) - 1

    X, Y, Z = np.eye(3)
    # Spine then neck: flexion about y, lateral bend about -x, axial rotation about z.
    j = add("spine_flexion", -1, lumbar, Y, Z)
    j = add("spine_lateral_bend", j, lumbar, -X, Z)
    trunk = add("spine_rotation", j, lumbar, Z, X)
    j = add("neck_flexion", trunk, neck, Y, Z)
    j = add("neck_lateral_bend", j, neck, -X, Z)
    head = add("neck_rotation", j, neck, Z, X)

    arm_frames, leg_frames = {}, {}
    for side in Side:
        s = side.sign
        shoulder = np.array([0.0, s * L("shoulder_width") / 2, shoulder_z])
        elbow = shoulder - [0.0, 0.0, L("upper_arm")]
        wrist = elbow - [0.0, 0.0, L("forearm")]
        down = -Z
        j = add(f"{side.value}_shoulder_flexion", trunk, shoulder, -Y, down)
        j = add(f"{side.value}_shoulder_abduction", j, shoulder, s * X, down)
        upper = add(f"{side.value}_shoulder_rotation", j, shoulder, -s * Z, X)
        j = add(f"{side.value}_elbow_flexion", upper, elbow, -Y, down)
        fore = add(f"{side.value}_forearm_pronation", j, elbow, -s * Z, X)
        j = add(f"{side.value}_wrist_flexion", fore, wrist, -s * X, down)
        hand = add(f"{side.value}_wrist_deviation", j, wrist, -Y, down)
        arm_frames[side] = (upper, fore, hand, shoulder, elbow, wrist)
    for side in Side:
        s = side.sign
        hip = np.array([0.0, s * L("hip_width") / 2, hip_z])
        knee = hip - [0.0, 0.0, L("thigh")]
        ankle = knee - [0.0, 0.0, L("shank")]
        j = add(f"{side.value}_hip_flexion", -1, hip, -Y, -Z)
        j = add(f"{side.value}_hip_abduction", j, hip, s * X, -Z)
        thigh = add(f"{side.value}_hip_rotation", j, hip, -s * Z, X)
        shank = add(f"{side.value}_knee_flexion", thigh, knee, Y, -Z)
        leg_frames[side] = (thigh, shank, hip, knee, ankle)

    def local(joint: int, p) -> np.ndarray:
        """A base-coordinate point of the zero posture, in the frame of ``joint``."""
        F = frames[joint]
        return F[:3, :3].T @ (np.asarray(p, float) - F[:3, 3])

    def capsule(name, joint, p0, p1, radius, part=None):
        return Capsule(name=name, frame=joint + 1, p0=local(joint, p0), p1=local(joint, p1),
                       radius=radius, part=part or name)

    r = a.radius
    shapes = [
        capsule("head", head, neck + [HEAD_FORWARD * H, 0, r("head")],
                vertex + [HEAD_FORWARD * H, 0, -r("head")], r("head")),
        capsule("torso", trunk, lumbar, neck - [0, 0, r("torso")], r("torso")),
    ]
    for side in Side:
        upper, fore, hand, shoulder, elbow, wrist = arm_frames[side]
        shapes += [
            capsule(f"{side.value}_upper_arm", upper, shoulder, elbow, r("upper_arm")),
            # The forearm's cap ends at the wrist, so it does not thicken the hand.
            capsule(f"{side.value}_forearm", fore, elbow, wrist + [0, 0, r("lower_arm")], r("lower_arm"),
                    part=f"{side.value}_lower_arm"),
        ]
        shapes += [capsule(name, hand, p0, p1, radius, part=f"{side.value}_lower_arm")
                   for name, p0, p1, radius in hand_capsules(a, side.value, wrist)]
    for side in Side:
        thigh, shank, hip, knee, ankle = leg_frames[side]
        shapes += [capsule(f"{side.value}_thigh", thigh, hip, knee, r("thigh")),
                   capsule(f"{side.value}_shank", shank, knee, ankle, r("shank"))]
    adjacent = [("head", "torso")]
    for side in Side:
        adjacent += [("torso", f"{side.value}_upper_arm"), (f"{side.value}_upper_arm", f"{side.value}_lower_arm"),
                     ("torso", f"{side.value}_thigh"), (f"{side.value}_thigh", f"{side.value}_shank")]
    body = Body(tuple(shapes), frozenset(frozenset(p) for p in adjacent))

    sight = math.radians(LINE_OF_SIGHT_DOWN_DEG)
    effectors = {"eyes": Effector(name="eyes", frame=head + 1, offset=local(head, eyes),
                                  direction=frames[head][:3, :3].T @ [math.cos(sight), 0, -math.sin(sight)])}
    for side in Side:
        hand, wrist = arm_frames[side][2], arm_frames[side][5]
        grip = wrist - [0.0, 0.0, GRIP_FRACTION * L("hand")]
        effectors[f"{side.value}_hand"] = Effector(name=f"{side.value}_hand", frame=hand + 1, offset=local(hand, grip))

    segments = _segments(a, frames, local, trunk, head, arm_frames, leg_frames, neck, vertex,
                         up(L("shoulder_height")))

    q_home = np.zeros(28)
    seat_height = 0.0
    if posture == "standing":
        base_z = hip_above_floor
    else:
        # Thighs horizontal, shanks vertical: the hip joint sits at knee height.
        base_z = L("ankle_height") + L("shank")
        seat_height = base_z - r("thigh")
        for side in Side:
            q_home[JOINT_NAMES.index(f"{side.value}_hip_flexion")] = math.pi / 2
            q_home[JOINT_NAMES.index(f"{side.value}_knee_flexion")] = math.pi / 2
    for side in Side:
        for name, angle in rest_arm_angles(a, shoulder_z, posture).items():
            q_home[JOINT_NAMES.index(f"{side.value}_{name}")] = angle
    base = np.eye(4)
    base[2, 3] = base_z
    return Mannequin(label=label, tree=KinematicTree(tuple(joints), base), body=body,
                     effectors=FrozenMap(effectors), groups=GROUPS, q_home=frozen_array(q_home),
                     segments=tuple(segments), anthropometry=a, posture=posture,
                     seat_height=seat_height)


def rest_arm_angles(a: Anthropometry, shoulder_z: float, posture: str) -> dict[str, float]:
    """The arm's joint angles [rad] of the rest posture, from the person's own lengths and radii.

    The arm is the straight chain of the upper arm, the forearm and the hand (wrist and forearm
    neutral); the hand's axis ends at ``ell`` = forearm + hand - hand thickness / 2 from the
    elbow. ``shoulder_z`` is the shoulder joint above the hip joints [m].

    * standing: the arms hang at the sides, abducted just enough that the arm's axis passes the
      top of the thigh (the hip joint) at c = thigh radius + forearm radius + ``REST_GAP``
      (the forearm passes the hip): with A = (shoulder width - hip width) / 2 and
      B = ``shoulder_z``, A cos(abd) + B sin(abd) = c (0 when the shoulders are wide enough).
    * seated: the upper arms hang, the elbows bend until the hand rests on the thigh (the
      thighs are horizontal at the hip joints' height). The hand rests thumb up, so its lowest
      point is the ulnar capsule's tip, w = (breadth - thickness) / 2 behind and below the
      axis end: with c = thigh radius + thickness / 2 + ``REST_GAP`` above the thigh's axis,
      ell cos(elbow) + w sin(elbow) = ``shoulder_z`` - upper arm - c. The shoulders rotate
      inward until the axis end lies over the thigh's axis: sin(rotation) = A / (ell sin(elbow)).

    Each angle is clipped to its joint's range. The tests check with FCL that the posture is
    free of the body's own capsules and the hand ``REST_GAP`` above the thigh, F5 to M95.
    """
    L, r = a.length, a.radius
    lateral = (L("shoulder_width") - L("hip_width")) / 2

    def clip(name: str, angle: float) -> float:
        lo, hi = joint_limits(name)
        return min(max(angle, lo), hi)

    if posture == "standing":
        c = r("thigh") + r("lower_arm") + REST_GAP
        abd = math.asin(min(1.0, c / math.hypot(lateral, shoulder_z))) - math.atan2(lateral, shoulder_z)
        return {"shoulder_abduction": clip("shoulder_abduction", max(0.0, abd))}
    t = L("hand_thickness")
    ell, w = L("forearm") + L("hand") - t / 2, (L("hand_breadth") - t) / 2
    c = r("thigh") + t / 2 + REST_GAP
    # ell cos(e) + w sin(e) = R cos(e - phi), R = hypot(ell, w), phi = atan2(w, ell)
    reach = math.hypot(ell, w)
    drop = min(1.0, max(-1.0, (shoulder_z - L("upper_arm") - c) / reach))
    elbow = max(0.0, math.atan2(w, ell) + math.acos(drop))
    across = lateral / (ell * math.sin(elbow)) if elbow > 0 else 0.0
    rotation = math.asin(min(1.0, max(-1.0, across)))
    return {"elbow_flexion": clip("elbow_flexion", elbow), "shoulder_rotation": clip("shoulder_rotation", rotation)}


def _segments(a, frames, local, trunk, head, arm_frames, leg_frames, neck, vertex, suprasternale_z):
    """de Leva (1996) segments: mass and centre of mass on the frame each segment moves with."""
    L = a.length

    def seg(name, joint, start, end, com_from, com_to, segment):
        com = np.asarray(com_from) + a.com_fraction(segment) * (np.asarray(com_to) - com_from)
        return Segment(name=name, frame=joint + 1, proximal=local(joint, start), distal=local(joint, end),
                       com=local(joint, com), mass_kg=a.segment_mass(segment))

    # Head: centre of mass measured from the vertex. Trunk: from suprasternale to mid-hip.
    suprasternale = np.array([0.0, 0.0, suprasternale_z])
    out = [seg("head", head, neck, vertex, vertex, neck, "head"),
           seg("trunk", trunk, np.zeros(3), suprasternale, suprasternale, np.zeros(3), "trunk")]
    for side in Side:
        upper, fore, hand, shoulder, elbow, wrist = arm_frames[side]
        met3 = wrist - [0.0, 0.0, PALM_FRACTION * L("hand")]
        out += [seg(f"{side.value}_upper_arm", upper, shoulder, elbow, shoulder, elbow, "upper_arm"),
                seg(f"{side.value}_forearm", fore, elbow, wrist, elbow, wrist, "forearm"),
                seg(f"{side.value}_hand", hand, wrist, met3, wrist, met3, "hand")]
    for side in Side:
        thigh, shank, hip, knee, ankle = leg_frames[side]
        # Foot from heel to toe tip, heel a quarter of the foot behind the ankle (modelling choice).
        heel = ankle + [-0.25 * L("foot_length"), 0.0, -L("ankle_height")]
        toe = heel + [L("foot_length"), 0.0, 0.0]
        out += [seg(f"{side.value}_thigh", thigh, hip, knee, hip, knee, "thigh"),
                seg(f"{side.value}_shank", shank, knee, ankle, knee, ankle, "shank"),
                seg(f"{side.value}_foot", shank, heel, toe, heel, toe, "foot")]
    return out
