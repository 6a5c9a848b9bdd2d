"""The hand: its shape, and where its grip centre stands off a surface it touches.

The hand is a flat plate of the person's own breadth and thickness (``hand_breadth``,
``hand_thickness`` of :class:`~kinematics.model.anthropometry.Anthropometry`: ANSUR II), from the
wrist to the fingertip. Its effector is the grip centre, on the plate's mid-plane
``GRIP_FRACTION`` of the hand's length from the wrist. A target given as a contact on a
surface (``Scene.add_contact``) is turned here into the grip centre's point for one person, so
no study has to guess a palm offset.
"""

from __future__ import annotations

import numpy as np

from kinematics.errors import check_choice
from kinematics.model.anthropometry import Anthropometry

__all__ = ["CONTACT_GAP", "GRIP_FRACTION", "PALM_FRACTION", "TOUCHES", "approach_standoff", "grip_standoff",
           "hand_capsules", "hand_clearance"]

# The grip centre and the third metacarpal head as fractions of hand length from the wrist:
# ANSUR II medians give palm length / hand length = 0.60 for both sexes (Gordon et al. 2014).
GRIP_FRACTION = 0.40
PALM_FRACTION = 0.60
# A hand on a surface hovers this far off it [m] (modelling choice): its shape stays
# collision-free, and a reach within the planner's eps (2 cm by default) touches.
CONTACT_GAP = 0.005
# The parts of the hand that touch: the palm flat on the surface (a mouse, keys, a box's side),
# or the fingertip pointing into it (a button, a touch screen).
TOUCHES = ("palm", "fingertip")
HAND_STRIPS = (("radial", 1.0), ("", 0.0), ("ulnar", -1.0))   # the hand's capsules across its breadth


def hand_capsules(a: Anthropometry, side: str, wrist: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """The hand's shape in the zero posture: (name, p0, p1, radius) of three capsules.

    Three parallel capsules of radius t / 2 (t the hand's thickness) across its breadth B,
    their axes (B - t) / 2 apart, so their outer sides span B and their tips reach the
    fingertip. In the zero posture the palm faces the thigh and the thumb points forward, so the
    breadth runs along x, the radial side ahead. ``side`` is "right" or "left", ``wrist`` the
    wrist joint in base coordinates; the middle capsule is ``{side}_hand``.
    """
    L = a.length
    t, breadth = L("hand_thickness"), L("hand_breadth")
    tip = np.asarray(wrist, float) - [0.0, 0.0, L("hand") - t / 2]
    out = []
    for strip, sign in HAND_STRIPS:
        across = np.array([sign * (breadth - t) / 2, 0.0, 0.0])
        name = f"{side}_hand" + (f"_{strip}" if strip else "")
        out.append((name, wrist + across, tip + across, t / 2))
    return out


def hand_clearance(a: Anthropometry) -> float:
    """The least distance [m] from the grip centre to anything the hand does not pass into:
    half the hand's thickness (the palm or the back flat against it)."""
    return a.length("hand_thickness") / 2


def grip_standoff(a: Anthropometry, touch: str) -> float:
    """How far [m] the grip centre stands off a surface the hand touches, along its normal.

    "palm": half the hand's thickness, the palm flat on it; "fingertip": the grip centre to
    the fingertip, (1 - ``GRIP_FRACTION``) of the hand's length, the fingers pointing into it.
    Either plus ``CONTACT_GAP``.
    """
    check_choice("touch", touch, TOUCHES)
    if touch == "palm":
        return hand_clearance(a) + CONTACT_GAP
    return (1.0 - GRIP_FRACTION) * a.length("hand") + CONTACT_GAP


def approach_standoff(a: Anthropometry, touch: str) -> float:
    """How far [m] the grip centre stands off the surface on the way to a contact, where the
    hand fits whatever its roll: half the hand's breadth plus ``CONTACT_GAP`` for "palm" (the
    palm flat or the hand on its edge), :func:`grip_standoff` for "fingertip" (at 0.6 of the
    hand's length off, any hand not pointing into the surface fits)."""
    check_choice("touch", touch, TOUCHES)
    if touch == "palm":
        return a.length("hand_breadth") / 2 + CONTACT_GAP
    return grip_standoff(a, touch)
