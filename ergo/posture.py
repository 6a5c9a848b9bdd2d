"""Anatomical angles of a posture, as an ergonomist reads them, vectorised over frames.

Angles that are one joint of cedo's mannequin (neck and trunk twist, neck flexion and side-bend
relative to the trunk, wrist flexion and deviation, forearm pronation) are read from q: the
mannequin's joints are those anatomical rotations by construction (``kinematics.model.human``).
Compound angles are measured on the frames, as a goniometer would: the trunk's inclination from
the vertical, the upper arm's flexion in the trunk's sagittal plane and its abduction out of it,
the elbow angle between the segments, and where the hand works relative to the body.

All angles are in radians; degrees appear only at the RULA boundary (``ergo.rula``). Arrays over
arms are (2, F): row 0 the right arm, row 1 the left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_array, fail
from kinematics.model import JOINT_NAMES, Mannequin, Side, joint_limits
from kinematics.model.body import world_points

from .rula_worksheet import NEUTRAL_TOL_DEG

# Modelling choices, written where they are used:
# the arm works out to the side when the forearm points out more than 45 deg from the
# forward-backward line in the transverse plane, and is within 60 deg of the horizontal (a
# hanging forearm works nowhere);
OUT_TO_SIDE_AZIMUTH = math.radians(45.0)
OUT_TO_SIDE_MAX_DROOP = math.radians(60.0)
# the forearm is "near the end of its range" of twist in the outer quarter of either side;
TWIST_NEAR_END_FRACTION = 0.75
# the mannequin has no shoulder girdle: the shoulder is reported raised when the upper arm is
# elevated beyond 90 deg, where the scapula elevates with it (scapulohumeral rhythm, Inman,
# Saunders & Abbott 1944, J. Bone Joint Surg. 26:1-30).
SHOULDER_RAISED_ELEVATION = math.radians(90.0)
# RULA's upper-arm flexion is read in the trunk's sagittal plane (McAtamney & Corlett 1993: the
# worksheet's side view, flexion/extension bands, abduction a separate +1). An arm within 10 deg
# of the trunk's lateral axis is seen end-on from the side (its sagittal projection is shorter
# than sin 10 deg of its length) and shows no readable flexion: cedo reads 0 there, and the arm
# scores by its abduction. The 10 deg is cedo's choice (the width of RULA's first neck band,
# as ``EvaluationSettings.flag_threshold_deg``).
END_ON_FROM_LATERAL = math.radians(10.0)

_J = {name: i for i, name in enumerate(JOINT_NAMES)}
_SIDES = tuple(Side)
# The frames of the shoulders, elbows and wrists, (right, left) each, in one gather.
_ARM_FRAMES = np.array([_J[f"{arm_side.value}_{joint}"] + 1 for joint in ("shoulder_flexion", "elbow_flexion",
                                                                           "wrist_flexion") for arm_side in _SIDES])
_SIGN = np.array([[arm_side.sign] for arm_side in _SIDES])                      # (2, 1)
_TWIST_LIMITS = np.array([joint_limits(f"{arm_side.value}_forearm_pronation") for arm_side in _SIDES])


@dataclass(frozen=True, eq=False)
class Posture:
    """Anatomical angles over F frames [rad]; per-arm arrays are (2, F): right, left.

    upper_arm_elevation : angle between the upper arm and the trunk's downward axis
    upper_arm_flexion : the angle of the upper arm's projection on the trunk's sagittal plane,
        from the trunk's downward axis, + forward (flexion), - backward (extension); 0 for an arm
        within ``END_ON_FROM_LATERAL`` of the trunk's lateral axis (no readable projection)
    upper_arm_abduction : the upper arm's angle out of the trunk's sagittal plane, + outward
    shoulder_raised, arm_across_midline, arm_out_to_side : (2, F) bool
    lower_arm_flexion : elbow angle, 0 straight
    wrist_flexion : + palmar flexion, - extension; wrist_deviation : + radial, - ulnar
    wrist_twist : forearm pronation from neutral (+ pronation); wrist_twist_near_end : (2, F) bool
    neck_flexion, neck_side_bend, neck_twist : relative to the trunk, (F,)
    trunk_flexion, trunk_side_bend : the trunk axis from the vertical; trunk_twist : axial, (F,)
    legs_supported : (F,) bool, both feet on the floor and balanced, or seated
    seated : bool
    """

    upper_arm_flexion: np.ndarray
    upper_arm_abduction: np.ndarray
    upper_arm_elevation: np.ndarray
    shoulder_raised: np.ndarray
    lower_arm_flexion: np.ndarray
    arm_across_midline: np.ndarray
    arm_out_to_side: np.ndarray
    wrist_flexion: np.ndarray
    wrist_deviation: np.ndarray
    wrist_twist: np.ndarray
    wrist_twist_near_end: np.ndarray
    neck_flexion: np.ndarray
    neck_side_bend: np.ndarray
    neck_twist: np.ndarray
    trunk_flexion: np.ndarray
    trunk_side_bend: np.ndarray
    trunk_twist: np.ndarray
    legs_supported: np.ndarray
    seated: bool

    @property
    def n_frames(self) -> int:
        return int(self.neck_flexion.shape[0])


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between row vectors (..., 3)."""
    cos = (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-15)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _shank_ends(mannequin: Mannequin) -> tuple:
    """The shanks' frames (2,), their lower ends in them (2, 3) and those ends' heights in the
    rest posture (2,) [m], in Side order; kept by the mannequin, as its rest never changes."""
    def build() -> tuple:
        shanks = [mannequin.body.shape(f"{side.value}_shank") for side in Side]
        frames = np.array([s.frame for s in shanks], dtype=np.int64)
        ends = np.array([s.p1 for s in shanks])
        return frames, ends, world_points(mannequin.fk(mannequin.q_home), frames, ends)[0, :, 2]
    return mannequin.derived("ergo.posture.shank_ends", build)


def _hand_ends(mannequin: Mannequin) -> tuple:
    """The hands' frames (2,) and offsets in them (2, 3), in Side order, then the shanks' lower
    ends' (2,) and (2, 3): the points of one ``world_points`` call; kept by the mannequin."""
    def build() -> tuple:
        hands = [mannequin.effector(f"{arm_side.value}_hand") for arm_side in _SIDES]
        frames, ends, _ = _shank_ends(mannequin)
        return (np.concatenate([[h.frame for h in hands], frames]).astype(np.int64),
                np.concatenate([np.array([h.offset for h in hands]), ends]))
    return mannequin.derived("ergo.posture.hand_ends", build)


def mannequin_posture(mannequin: Mannequin, Q: ArrayLike, *, frames: np.ndarray | None = None) -> Posture:
    """The anatomical angles of a mannequin along postures Q.

    Parameters
    ----------
    mannequin : kinematics.model.Mannequin
    Q : (F, 28) or (28,) float, joint angles [rad]
    frames : (F, 29, 4, 4) float or None, ``mannequin.fk(Q)`` when the caller has it already

    Returns
    -------
    Posture
    """
    if not isinstance(mannequin, Mannequin):
        raise fail("mannequin", mannequin, "expected a kinematics.model.human.Mannequin")
    Q = mannequin.tree.check_q(Q, "Q")
    T = mannequin.tree.frames(Q, frames)
    F = Q.shape[0]
    pelvis = T[:, 0, :3, :3]
    trunk = T[:, _J["spine_rotation"] + 1, :3, :3]          # x forward, y left, z along the trunk

    # Trunk inclination from the vertical, in the pelvis's sagittal and frontal planes.
    axis = np.einsum("fij,fj->fi", pelvis.transpose(0, 2, 1), trunk[:, :, 2])
    trunk_flexion = np.arctan2(axis[:, 0], axis[:, 2])
    trunk_side_bend = np.arctan2(axis[:, 1], axis[:, 2])

    def in_trunk(v: np.ndarray) -> np.ndarray:           # (2, F, 3) world -> trunk coordinates
        # An einsum per arm: one over both is 3x slower (its inner loop is the 3 coordinates).
        return np.stack([np.einsum("fji,fj->fi", trunk, arm) for arm in v])

    # Both arms at once, (2, F) rows in Side order (right, left): each element the arithmetic of
    # the former loop over the arms (the same ufuncs and einsum reductions), half the calls.
    # The joints' origins and the hands' (and shanks') points each in one gather, as (2, F, 3)
    # C-ordered arrays like the former stacks (the einsums below see the same layouts).
    sides, s = _SIDES, _SIGN

    def q_of(joint: str) -> np.ndarray:
        return Q[:, [_J[f"{arm_side.value}_{joint}"] for arm_side in sides]].T

    origins = np.ascontiguousarray(T[:, _ARM_FRAMES, :3, 3])   # (6, F, 3): the index and the 3 lead
    shoulder, elbow, wrist = origins[0:2], origins[2:4], origins[4:6]
    standing = mannequin.posture != "seated"
    # Each point's own R @ p + t (world_points rounds as Effector.position), the same bits.
    points = world_points(T, *_hand_ends(mannequin)) if standing \
        else world_points(T, *(a[:2] for a in _hand_ends(mannequin)))
    hand = np.ascontiguousarray(points[:, :2].transpose(1, 0, 2))
    upper_w, fore_w = elbow - shoulder, wrist - elbow
    u = in_trunk(upper_w)                                    # upper arm, trunk coordinates
    u = u / np.linalg.norm(u, axis=2, keepdims=True)
    elevation = np.arccos(np.clip(-u[..., 2], -1.0, 1.0))
    # RULA's two upper-arm measures, separated as the worksheet does: flexion (+) or
    # extension (-) is the angle of the arm's projection on the trunk's sagittal plane
    # (x-z), seen from the side; abduction is the angle out of that plane, + away from the
    # body, scored as the worksheet's +1 (``EvaluationSettings.abducted_threshold_deg``).
    # An arm raised sideways therefore has no flexion and is not scored on the flexion
    # bands a second time. (The mannequin's shoulder flexes about the trunk's lateral axis,
    # then abducts: its two joints are exactly these angles while the arm is below the
    # lateral axis.) Seen end-on, near the lateral axis, the projection has no direction.
    sagittal = np.hypot(u[..., 0], u[..., 2])
    flex = np.where(sagittal > math.sin(END_ON_FROM_LATERAL), np.arctan2(u[..., 0], -u[..., 2]), 0.0)
    abd = np.arcsin(np.clip(s * u[..., 1], -1.0, 1.0))
    elbow_angle = _angle(upper_w, fore_w)
    twist = q_of("forearm_pronation")
    lo, hi = _TWIST_LIMITS[:, :1], _TWIST_LIMITS[:, 1:]
    twist_end = (twist >= TWIST_NEAR_END_FRACTION * hi) | (twist <= TWIST_NEAR_END_FRACTION * lo)
    # "beyond 90 deg" with the worksheet's boundary tolerance: an arm at 90 deg through
    # forward kinematics (90 + 1e-14) is at the boundary, not beyond it.
    raised = elevation > SHOULDER_RAISED_ELEVATION + math.radians(NEUTRAL_TOL_DEG)
    # Where the hand works: across the trunk's midsagittal plane, or out to the side.
    h = in_trunk(hand - T[:, _J["spine_rotation"] + 1, :3, 3])
    across = s * h[..., 1] < 0.0
    fore = in_trunk(fore_w)
    fore = fore / np.linalg.norm(fore, axis=2, keepdims=True)
    outward = s * fore[..., 1]
    out_to_side = ((outward > np.abs(fore[..., 0]) * math.tan(OUT_TO_SIDE_AZIMUTH))
                   & (np.hypot(fore[..., 0], fore[..., 1]) >= math.cos(OUT_TO_SIDE_MAX_DROOP)))
    arms = {"flex": flex, "abd": abd, "elev": elevation, "elbow": elbow_angle, "wflex": q_of("wrist_flexion"),
            "wdev": q_of("wrist_deviation"), "twist": twist}
    flags = {"raised": raised, "across": across, "side": out_to_side, "twist_end": twist_end}

    if not standing:
        legs = np.ones(F, dtype=bool)
    else:
        # Both feet on the floor: each shank's lower end within 2 cm of its rest height.
        z0 = _shank_ends(mannequin)[2]
        z = points[:, 2:, 2]
        legs = np.ones(F, dtype=bool)
        for k in range(len(Side)):
            legs &= np.abs(z[:, k] - z0[k]) < 0.02

    return Posture(
        upper_arm_flexion=arms["flex"], upper_arm_abduction=arms["abd"], upper_arm_elevation=arms["elev"],
        shoulder_raised=flags["raised"], lower_arm_flexion=arms["elbow"],
        arm_across_midline=flags["across"], arm_out_to_side=flags["side"],
        wrist_flexion=arms["wflex"], wrist_deviation=arms["wdev"], wrist_twist=arms["twist"],
        wrist_twist_near_end=flags["twist_end"],
        neck_flexion=Q[:, _J["neck_flexion"]].copy(), neck_side_bend=Q[:, _J["neck_lateral_bend"]].copy(),
        neck_twist=Q[:, _J["neck_rotation"]].copy(),
        trunk_flexion=trunk_flexion, trunk_side_bend=trunk_side_bend, trunk_twist=Q[:, _J["spine_rotation"]].copy(),
        legs_supported=legs, seated=mannequin.posture == "seated",
    )


def planar_arm_posture(Q: ArrayLike, *, arm: Side | str = "right") -> Posture:
    """The planar RRR read as a sagittal arm: joint 1 the shoulder, 2 the elbow, 3 the wrist.

    The robot's x axis is forward and its y axis up, so joint 1 at 0 holds the upper arm
    horizontally forward (90 deg of flexion) and at -90 deg lets it hang. Joint 2 is the
    elbow's flexion and joint 3 the wrist's (its sign is flexion/extension, which RULA reads
    by magnitude). Neck and trunk are upright, the legs supported, the other arm hanging; the
    arm works in its sagittal plane, neither across the body nor out to the side.

    Parameters
    ----------
    Q : (F, 3) or (3,) float, the robot's joint angles [rad]
    arm : Side or {"right", "left"}, which arm the robot stands for

    Returns
    -------
    Posture
    """
    Q = check_finite_array("Q", np.atleast_2d(np.asarray(Q, dtype=float)), (None, 3))
    row = tuple(Side).index(Side.parse("arm", arm))
    F = Q.shape[0]
    zero2, zeros, false2 = np.zeros((2, F)), np.zeros(F), np.zeros((2, F), dtype=bool)
    flex = zero2.copy()
    flex[row] = _wrap(Q[:, 0] + math.pi / 2)
    elev = np.abs(flex)
    elbow, wrist = zero2.copy(), zero2.copy()
    elbow[row] = np.abs(_wrap(Q[:, 1]))
    wrist[row] = _wrap(Q[:, 2])
    raised = false2.copy()
    raised[row] = elev[row] > SHOULDER_RAISED_ELEVATION
    return Posture(
        upper_arm_flexion=flex, upper_arm_abduction=zero2.copy(), upper_arm_elevation=elev,
        shoulder_raised=raised, lower_arm_flexion=elbow, arm_across_midline=false2.copy(),
        arm_out_to_side=false2.copy(), wrist_flexion=wrist, wrist_deviation=zero2.copy(),
        wrist_twist=zero2.copy(), wrist_twist_near_end=false2.copy(), neck_flexion=zeros.copy(),
        neck_side_bend=zeros.copy(), neck_twist=zeros.copy(), trunk_flexion=zeros.copy(),
        trunk_side_bend=zeros.copy(), trunk_twist=zeros.copy(), legs_supported=np.ones(F, dtype=bool),
        seated=False,
    )


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi
