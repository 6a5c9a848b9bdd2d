"""Joint statics: the moments that gravity and a held load put on the joints, and the strengths
that resist them.

Postures are held (no inertia). The moment at a joint is that of the weights of every segment the
joint carries, plus a load at an effector, about the joint centre. Strengths are isometric
maximum voluntary contractions (MVC) [N.m] of one person, from published regressions and means
(the sources of every number are listed in ``docs/sources.md``).

Units: SI (N.m, kg, m, m/s^2, years for age).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_choice, check_finite_array, check_finite_number, fail
from kinematics.frozen import FrozenMap
from kinematics.model import Anthropometry, Mannequin, PlanarRobot, Side
from kinematics.model.body import world_points

__all__ = [
    "DEFAULT_AGE_YEARS", "G", "HARBO_AGE_RANGE", "HARBO_ISOMETRIC", "NECK_NM", "STATIC_JOINTS",
    "TRUNK_EXTENSION_NM", "JointStrength", "JointTorques", "carried_segments", "joint_strength", "joint_torques",
    "planar_joint_torques",
]

G = 9.81  # standard gravity [m/s^2] (rounded; 9.80665 by definition)
# What joint_torques reads of each mannequin (carried_segments), weakly by mannequin.
# The checked gravity vectors (_gravity), by the bits of g and the direction.
_GRAVITY: dict = {}

# The joints whose static moment is computed on the mannequin -> the joint of
# kinematics.model.human.JOINT_NAMES whose frame origin is the joint centre and whose z axis is
# the "main" axis. Legs are left out: standing, the ground carries them, and their distal weight
# is not what their muscles hold.
STATIC_JOINTS = FrozenMap({
    "right_shoulder": "right_shoulder_flexion",
    "left_shoulder": "left_shoulder_flexion",
    "right_elbow": "right_elbow_flexion",
    "left_elbow": "left_elbow_flexion",
    "trunk": "spine_flexion",      # lumbar (about L5/S1) pivot of the spine
    "neck": "neck_flexion",
})

# Harbo, Brincks & Andersen 2012 (Eur. J. Appl. Physiol. 112:267-275), isometric peak torque
# [N.m] = I + A*age[yr] + H*height[m] + W*mass[kg].
HARBO_ISOMETRIC = FrozenMap({
    #                         (I,     A,     H,    W)
    ("shoulder", "male"):   (-30.8, -0.24, 36.0, 0.49),   # shoulder abduction isometric, men
    ("shoulder", "female"): (-28.2, -0.21, 35.0, 0.29),   # shoulder abduction isometric, women
    ("elbow", "male"):      (-23.8, -0.13, 22.0, 0.51),   # elbow flexion isometric, men
    ("elbow", "female"):    (6.9, -0.13, 9.0, 0.18),      # elbow flexion isometric, women
})
HARBO_AGE_RANGE = (15.0, 83.0)  # the ages of Harbo et al.'s subjects [yr]: the regression's domain
DEFAULT_AGE_YEARS = 30.0        # modelling choice: Anthropometry carries no age

# Neck, maximum isometric moments (extensors, flexors) [N.m]: men measured (Ann. Biomed. Eng. 2014,
# doi:10.1007/s10439-014-1046-0); women derived from them with the female/male ratios of Vasavada,
# Danaraj & Siegmund 2008 (20% weaker in extension, 32% in flexion).
NECK_NM = FrozenMap({
    "male":   (51.0, 30.0),
    "female": (51.0 * (1 - 0.20), 30.0 * (1 - 0.32)),
})

# Trunk (lumbar) extension [N.m]: men 225 (unconfirmed, recalled Stobbe 1982); women 0.65 of men
# (Spine 20(2):160-168, 1995: women 60-70% of men). Pass ``strengths=`` to replace it.
TRUNK_EXTENSION_NM = FrozenMap({"male": 225.0, "female": 225.0 * 0.65})


# --------------------------------------------------------------------------- strength
@dataclass(frozen=True)
class JointStrength:
    """Isometric strength of one joint [N.m], by the direction of the moment it must resist.

    resist_flexing_nm : strength against a load moment with a positive component about the joint's
        main (flexion) axis, i.e. of the muscles that extend (for the neck: the extensors)
    resist_extending_nm : against a negative component (the flexors)
    source : where the numbers come from
    """

    joint: str
    resist_flexing_nm: float
    resist_extending_nm: float
    source: str


def joint_strength(joint: str, anthropometry: Anthropometry, *,
                   age_years: float = DEFAULT_AGE_YEARS) -> JointStrength:
    """Isometric strength of a static joint for one person.

    Shoulder and elbow: Harbo et al. 2012 (:data:`HARBO_ISOMETRIC`); neck: :data:`NECK_NM`;
    trunk: :data:`TRUNK_EXTENSION_NM`.

    Parameters
    ----------
    joint : one of :data:`STATIC_JOINTS`
    anthropometry : kinematics.model.Anthropometry (sex, stature [m], mass [kg])
    age_years : float in :data:`HARBO_AGE_RANGE` [yr], default 30

    Returns
    -------
    JointStrength [N.m]

    Notes
    -----
    Shoulder and elbow come from one direction each (shoulder abduction, elbow flexion: the
    muscles that hold a raised arm and a loaded forearm) and are used for both directions; the
    trunk uses its extension strength for both directions, which overstates the capacity when
    leaning back. Only the neck has both directions.
    """
    check_choice("joint", joint, STATIC_JOINTS)
    age = check_finite_number("age_years", age_years, low=HARBO_AGE_RANGE[0], high=HARBO_AGE_RANGE[1])
    sex = anthropometry.sex
    if joint.endswith("shoulder") or joint.endswith("elbow"):
        part = "shoulder" if joint.endswith("shoulder") else "elbow"
        intercept, per_year, per_m, per_kg = HARBO_ISOMETRIC[(part, sex)]
        s = intercept + per_year * age + per_m * anthropometry.stature_m + per_kg * anthropometry.mass_kg
        if s <= 0:
            raise fail("anthropometry", anthropometry.describe(),
                       f"Harbo et al.'s {part} regression gives no positive strength for this person")
        return JointStrength(joint, s, s, "Harbo, Brincks & Andersen 2012 isometric regression")
    if joint == "neck":
        ext, flex = NECK_NM[sex]
        return JointStrength(joint, ext, flex,
                             "Ann Biomed Eng 2014 (men); Vasavada et al. 2008 ratios (women)")
    s = TRUNK_EXTENSION_NM[sex]
    return JointStrength(joint, s, s, "UNCONFIRMED men (recalled Stobbe 1982); Spine 1995 F/M ratio")


# --------------------------------------------------------------------------- torques
@dataclass(frozen=True, eq=False)
class JointTorques:
    """Static joint moments of gravity and a held load, for N postures.

    names : tuple of J joint names
    moment : (N, J, 3) float, load moment vector about each joint centre, world frame [N.m]
    magnitude : (N, J) float, |moment| [N.m]
    axial : (N, J) float, moment component about the joint's main axis (the z axis of its
        frame; positive tends to increase that joint's angle) [N.m]
    """

    names: tuple
    moment: np.ndarray
    magnitude: np.ndarray
    axial: np.ndarray


def _gravity(g: float, direction: ArrayLike) -> np.ndarray:
    """The gravity vector [m/s^2]; a float g and a tuple of 3 floats (every call's defaults)
    kept by their bits (a -0.0 is not 0.0), read-only: checked and divided once."""
    if type(g) is float and type(direction) is tuple and len(direction) == 3 \
            and all(type(c) is float for c in direction):
        key = struct.pack("4d", g, *direction)
        got = _GRAVITY.get(key)
        if got is None:
            if len(_GRAVITY) > 64:           # a study varying gravity: keep the cache small
                _GRAVITY.clear()
            got = _GRAVITY[key] = _checked_gravity(g, direction)
            got.setflags(write=False)
        return got
    return _checked_gravity(g, direction)


def _checked_gravity(g: float, direction: ArrayLike) -> np.ndarray:
    g = check_finite_number("g", g, low=0.0)
    d = check_finite_array("gravity_direction", direction, (3,))
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        raise fail("gravity_direction", d.tolist(), "must be a non-zero vector")
    return g * d / n


@numba.njit(cache=True, nogil=True)
def _moments(T, joint_frames, carries, points, forces):  # pragma: no cover - compiled
    """M (N, J, 3): about each joint centre, the moments (point - centre) x force of the items
    the joint carries (``carries[c, k]``), added in item order: the products, differences and
    sums of the former numpy loop over joints and items, in the same order, so the same bits."""
    N, K, J = points.shape[0], points.shape[1], joint_frames.shape[0]
    M = np.zeros((N, J, 3))
    for c in range(J):
        jf = joint_frames[c]
        for k in range(K):
            if not carries[c, k]:
                continue
            fx, fy, fz = forces[k, 0], forces[k, 1], forces[k, 2]
            for n in range(N):
                vx = points[n, k, 0] - T[n, jf, 0, 3]
                vy = points[n, k, 1] - T[n, jf, 1, 3]
                vz = points[n, k, 2] - T[n, jf, 2, 3]
                M[n, c, 0] += vy * fz - vz * fy
                M[n, c, 1] += vz * fx - vx * fz
                M[n, c, 2] += vx * fy - vy * fx
    return M


@numba.njit(cache=True, nogil=True)
def _axial(M, T, joint_frames):  # pragma: no cover - compiled
    """(N, J): each moment M (N, J, 3) on its joint frame's z axis, summed in the order of the
    former numpy einsum over the axis (0 + x + y + z, products unfused), so the same bits."""
    N, J = M.shape[0], M.shape[1]
    out = np.empty((N, J))
    for n in range(N):
        for c in range(J):
            jf = joint_frames[c]
            s = 0.0
            s += M[n, c, 0] * T[n, jf, 0, 2]
            s += M[n, c, 1] * T[n, jf, 1, 2]
            s += M[n, c, 2] * T[n, jf, 2, 2]
            out[n, c] = s
    return out


def _torques(T, joint_frames, ancestors, item_frames, points, forces, names) -> JointTorques:
    """Moments about the origins of ``joint_frames`` of the forces of K items.

    item_frames : (K,) the frame each item is fixed in; points : (N, K, 3) where its force acts
    [m]; forces : (K, 3) [N]. An item counts at a joint when that joint moves its frame
    (``ancestors[frame, joint]``).
    """
    joint_frames = np.asarray(joint_frames, dtype=np.int64)
    carries = ancestors[np.asarray(item_frames, dtype=np.int64)][:, joint_frames - 1].T
    M = _moments(T, joint_frames, np.ascontiguousarray(carries), np.ascontiguousarray(points),
                 np.ascontiguousarray(forces, dtype=float))
    axial = _axial(M, T, joint_frames)
    M.setflags(write=False)
    mag = np.linalg.norm(M, axis=-1)
    mag.setflags(write=False)
    axial.setflags(write=False)
    return JointTorques(names=tuple(names), moment=M, magnitude=mag, axial=axial)


def joint_torques(mannequin: Mannequin, Q: ArrayLike, load_kg: float = 0.0, hand: Side | str = "right",
                  g: float = G, *, gravity_direction: ArrayLike = (0.0, 0.0, -1.0),
                  frames: np.ndarray | None = None) -> JointTorques:
    """Static moments at the shoulders, elbows, trunk (lumbar pivot) and neck, vectorised over Q.

    The moment at a joint is that of the weights of every segment the joint carries (de Leva
    masses and centres of mass from ``mannequin.segments``) plus the weight of ``load_kg`` held at
    the ``hand`` effector, about the joint centre (the origin of the frame of the joint named in
    :data:`STATIC_JOINTS`).

    Parameters
    ----------
    mannequin : kinematics.model.Mannequin
    Q : (N, 28) or (28,) float, postures [rad]
    load_kg : float >= 0, mass held in the hand [kg]
    hand : Side or {"right", "left"}, the hand that holds it
    g : float >= 0, gravitational acceleration [m/s^2]
    gravity_direction : (3,) float, world direction of gravity (default -z)
    frames : (N, 29, 4, 4) float or None, ``mannequin.fk(Q)`` when the caller has it already

    Returns
    -------
    JointTorques with names = tuple(STATIC_JOINTS) (J = 6).

    Notes
    -----
    The trunk segment of de Leva runs from suprasternale to mid-hip and moves rigidly with the
    spine, so its whole weight (pelvis included) counts at the lumbar pivot; this overstates the
    trunk moment a little in flexion.
    """
    side = Side.parse("hand", hand)
    load_kg = check_finite_number("load_kg", load_kg, low=0.0)
    gv = _gravity(g, gravity_direction)
    T = mannequin.tree.frames(mannequin.tree.check_q(Q, "Q"), frames)
    item_frames, local, masses, joints = carried_segments(mannequin)
    forces = masses[:, None] * gv                  # each segment's mass_kg * gv, as before
    if load_kg > 0:
        eff = mannequin.effector(f"{side.value}_hand")
        local = np.vstack([local, eff.offset])
        forces = np.vstack([forces, load_kg * gv])
        item_frames = np.append(item_frames, eff.frame)
    points = world_points(T, item_frames, local)
    return _torques(T, joints, mannequin.tree.ancestors, item_frames, points, forces, STATIC_JOINTS)


def carried_segments(mannequin: Mannequin) -> tuple:
    """The frames (K,), centres of mass in them (K, 3) [m] and masses (K,) [kg] of the segments
    some joint of :data:`STATIC_JOINTS` carries, and those joints' frames (J,): kept by the mannequin,
    as they never change (built for every case of every design otherwise). The legs,
    which no static joint carries, would be posed in every frame for no moment (``_moments``
    skips them: the same sums)."""
    def build() -> tuple:
        joints = np.array([mannequin.tree.index(j) + 1 for j in STATIC_JOINTS.values()], dtype=np.int64)
        held = [s for s in mannequin.segments if mannequin.tree.ancestors[s.frame][joints - 1].any()]
        got = (np.array([s.frame for s in held], dtype=np.int64), np.array([s.com for s in held]).reshape(-1, 3),
               np.array([s.mass_kg for s in held], dtype=float), joints)
        for a in got:
            a.setflags(write=False)
        return got
    return mannequin.derived("ergo.statics.items", build)


def planar_joint_torques(robot: PlanarRobot, Q: ArrayLike, link_mass_kg: ArrayLike, *,
                         payload_kg: float = 0.0, g: float = G,
                         gravity_direction: ArrayLike = (0.0, -1.0, 0.0)) -> JointTorques:
    """Static moments of gravity at the joints of a planar robot (the paper's RRR), vectorised.

    Each link is the box of ``robot.body`` (kinematics.model.planar_robot) with its mass at its
    centre; a payload sits at the ``"tip"`` effector. The default gravity is -y of the base frame:
    the robot's plane is taken as vertical, with y up. The paper gives no link masses, so they are
    a parameter.

    Parameters
    ----------
    robot : kinematics.model.PlanarRobot
    Q : (N, n) or (n,) float [rad]
    link_mass_kg : float or (n,) float >= 0 [kg]
    payload_kg : float >= 0 [kg]
    g : float >= 0 [m/s^2]
    gravity_direction : (3,) float, world direction (default (0, -1, 0))

    Returns
    -------
    JointTorques with names = robot.tree.names; ``axial`` is the moment about each joint's z axis
    (the plane's normal), the whole moment when gravity lies in the plane.
    """
    n = robot.tree.n
    masses = np.broadcast_to(check_finite_array("link_mass_kg", link_mass_kg), (n,)).astype(float)
    if np.any(masses < 0):
        raise fail("link_mass_kg", masses.tolist(), "every link mass must be >= 0")
    payload_kg = check_finite_number("payload_kg", payload_kg, low=0.0)
    gv = _gravity(g, gravity_direction)
    T = robot.fk(Q)
    links = robot.body.shapes
    if len(links) != n:
        raise fail("robot", robot.label, f"expected one link shape per joint ({n})")
    items = [(b.frame, b.world_pose(T)[:, :3, 3], m * gv) for b, m in zip(links, masses, strict=True)]
    if payload_kg > 0:
        tip = robot.effector("tip")
        items.append((tip.frame, tip.position(T), payload_kg * gv))
    points = np.stack([p for _, p, _ in items], axis=1)
    return _torques(T, range(1, n + 1), robot.tree.ancestors, [f for f, _, _ in items], points,
                    np.array([f for _, _, f in items]), robot.tree.names)
