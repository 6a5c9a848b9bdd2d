"""Canonical landmarks of a capture: their names, how a BVH skeleton's joint names map to them,
the Plug-in Gait marker set, and the check that a capture has the landmarks a step needs."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

from kinematics.errors import InputError, check_choice
from kinematics.frozen import FrozenMap
from kinematics.model import Side

if TYPE_CHECKING:   # for annotations only: both capture types call require_landmarks
    from kinematics.mocap.capture import Capture

# Canonical landmarks. ``shoulder`` is the glenohumeral joint, ``hand_end`` the far end of the
# hand (the middle fingertip, or the hand's end site when the skeleton has no fingers);
# ``knuckle`` (optional) the head of the third metacarpal, whose direction from the wrist is
# the hand's axis whatever the fingers do.
TRUNK_LANDMARKS = ("hips", "spine", "chest", "neck", "head")
ARM_LANDMARKS = ("shoulder", "elbow", "wrist", "hand_end")
OPTIONAL_ARM_LANDMARKS = ("knuckle",)
LANDMARKS = TRUNK_LANDMARKS + tuple(f"{side.value}_{name}" for side in Side
                                    for name in ARM_LANDMARKS + OPTIONAL_ARM_LANDMARKS)
# What body_frame needs.
FRAME_LANDMARKS = ("hips", "neck", "right_shoulder", "left_shoulder")
SIDES = tuple(s.value for s in Side)    # 0.1's kinematics.mocap.SIDES (deprecated: use kinematics.model.Side)


def arm_landmarks(side: Side) -> tuple[str, ...]:
    """The required landmarks of one arm, shoulder to hand end (``"right_shoulder"``, ...)."""
    return tuple(f"{side.value}_{k}" for k in ARM_LANDMARKS)


def _norm_name(name: str) -> str:
    """Namespace ('mixamorig:') dropped, lower case, no separators: 'Left_Arm' -> 'leftarm'."""
    return re.sub(r"[\s_\-.]", "", name.rsplit(":", 1)[-1]).lower()


_TRUNK_NAMES = FrozenMap({
    "hips": ("Hips", "Pelvis", "Hip"),
    "spine": ("Spine", "Chest", "Spine1", "Abdomen"),
    "chest": ("Chest2", "Spine2", "Chest", "Spine1", "Spine3", "Spine"),
    "neck": ("Neck", "Neck1"),
    "head": ("Head",),
})
# Arm conventions, tried in this order; {S} is Left or Right. Mixamo/CMU first: there
# "<S>Shoulder" is the clavicle, so the plain reading (MocapBank's "<S>Shoulder" = glenohumeral
# joint, with "<S>Collar" as the clavicle) only applies when "<S>Arm"/"<S>ForeArm" are absent.
_ARM_CONVENTIONS = (
    ("mixamo/CMU", {"shoulder": ("{S}Arm",), "elbow": ("{S}ForeArm",), "wrist": ("{S}Hand",),
                    "hand_end": ("{S}HandMiddle4", "{S}HandMiddle3_end", "{S}HandMiddle3",
                                 "{S}HandMiddle_end", "{S}Hand_end", "{S}HandEnd"),
                    "knuckle": ("{S}HandMiddle1",)}),
    ("plain", {"shoulder": ("{S}Shoulder",), "elbow": ("{S}Elbow",), "wrist": ("{S}Wrist",),
               "hand_end": ("{S}Hand_end", "{S}Wrist_end", "{S}Hand"), "knuckle": ("{S}HandMiddle1",)}),
    ("upper/lower arm", {"shoulder": ("{S}UpperArm", "{S}UpArm"), "elbow": ("{S}LowerArm", "{S}LowArm",
                                                                         "{S}Forearm"),
                         "wrist": ("{S}Hand",), "hand_end": ("{S}Hand_end", "{S}HandEnd"),
                         "knuckle": ("{S}HandMiddle1",)}),
)


def skeleton_landmarks(joint_names: Sequence[str], parents: Sequence[int]) -> dict[str, str]:
    """Recognise the canonical landmarks of a BVH skeleton by its joint names.

    Names are compared without a namespace prefix (``mixamorig:``), case and separators. Arms
    are read with the first convention whose shoulder -> elbow -> wrist chain exists (each the
    descendant of the previous): ``<S>Arm/<S>ForeArm/<S>Hand`` (Mixamo, CMU; ``<S>Shoulder``
    is the clavicle there), then ``<S>Shoulder/<S>Elbow/<S>Wrist`` (MocapBank, with
    ``<S>Collar`` the clavicle), then ``<S>UpperArm/<S>LowerArm/<S>Hand``. The hand end is the
    middle fingertip or the hand's end site, failing a name the wrist's deepest descendant; the
    knuckle is ``<S>HandMiddle1`` when the skeleton has fingers. The hips fall back to the
    first root.

    Parameters
    ----------
    joint_names : sequence of J str
    parents : (J,) int, -1 for roots

    Returns
    -------
    dict landmark -> joint name, for the landmarks found (possibly none).
    """
    names = list(joint_names)
    parents = [int(p) for p in parents]
    lookup: dict[str, int] = {}
    for i, n in enumerate(names):
        lookup.setdefault(_norm_name(n), i)

    def find(candidates, side="") -> int | None:
        for c in candidates:
            i = lookup.get(_norm_name(c.replace("{S}", side)))
            if i is not None:
                return i
        return None

    def descends(child: int, ancestor: int) -> bool:
        while child >= 0:
            child = parents[child]
            if child == ancestor:
                return True
        return False

    out: dict[str, str] = {}
    for key, candidates in _TRUNK_NAMES.items():
        i = find(candidates)
        if i is not None:
            out[key] = names[i]
    if "hips" not in out and names:
        out["hips"] = names[0]
    for side in Side:
        S = side.value.capitalize()
        for _, conv in _ARM_CONVENTIONS:
            sh, el, wr = (find(conv[k], S) for k in ("shoulder", "elbow", "wrist"))
            if sh is None or el is None or wr is None or not (descends(el, sh) and descends(wr, el)):
                continue
            for key, i in (("shoulder", sh), ("elbow", el), ("wrist", wr)):
                out[f"{side.value}_{key}"] = names[i]
            end = find(conv["hand_end"], S)
            if end is None or not descends(end, wr):
                end = _farthest_leaf(wr, parents)
            if end is not None:
                out[f"{side.value}_hand_end"] = names[end]
            knuckle = find(conv["knuckle"], S)
            if knuckle is not None and descends(knuckle, wr):
                out[f"{side.value}_knuckle"] = names[knuckle]
            break
    return out


def _farthest_leaf(root: int, parents: list[int]) -> int | None:
    """The leaf below ``root`` with the longest chain of joints (a proxy when offsets are unknown)."""
    children: dict[int, list[int]] = {}
    for i, p in enumerate(parents):
        children.setdefault(p, []).append(i)
    best, best_depth = None, 0
    stack = [(c, 1) for c in children.get(root, [])]
    while stack:
        i, depth = stack.pop()
        kids = children.get(i, [])
        if not kids and depth > best_depth:
            best, best_depth = i, depth
        stack.extend((c, depth + 1) for c in kids)
    return best


def require_landmarks(source: Capture, names: Sequence[str]) -> None:
    """Raise InputError unless ``source`` maps every landmark in ``names``.

    The message lists the landmarks missing and the joint names (or marker labels) found, so a
    caller can map them by hand with ``with_landmarks``.
    """
    for n in names:
        check_choice("landmark", n, LANDMARKS)
    missing = [n for n in names if n not in source.landmark_map]
    if missing:
        # A Motion has joint names, a MarkerSet marker labels (this module imports neither).
        skeleton = hasattr(source, "joint_names")
        kind = "joints" if skeleton else "marker labels"
        found = source.joint_names if skeleton else source.labels
        raise InputError(
            f"{source.source or 'capture'}: skeleton not recognised: landmarks missing: "
            + ", ".join(missing) + f"; {kind} found: " + ", ".join(found)
            + "; map them by hand with .with_landmarks({landmark: name})")


# Plug-in Gait (Vicon) upper-body marker names. A landmark given as several markers is their
# mean: the wrist centre lies between the radial (WRA) and ulnar (WRB) wrist-bar markers, the
# pelvis centre among the iliac spine markers. The shoulder marker (SHO) sits on the acromion,
# a few cm above the glenohumeral centre, and FIN on the second metacarpal head, not the
# fingertip: directions from them approximate the segments' axes.
PLUG_IN_GAIT = FrozenMap({
    "hips": ("LASI", "RASI", "LPSI", "RPSI"),
    "spine": ("T10", "STRN"),
    "chest": ("CLAV", "T10"),
    "neck": ("C7", "CLAV"),
    "head": ("LFHD", "RFHD", "LBHD", "RBHD"),
    "right_shoulder": ("RSHO",), "right_elbow": ("RELB",), "right_wrist": ("RWRA", "RWRB"),
    "right_hand_end": ("RFIN",),
    "left_shoulder": ("LSHO",), "left_elbow": ("LELB",), "left_wrist": ("LWRA", "LWRB"),
    "left_hand_end": ("LFIN",),
})


