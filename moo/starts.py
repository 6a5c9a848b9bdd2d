"""A case's start posture: the person's rest posture (``q_home``: seated, the hands resting on
the thighs; standing, the arms hanging), or the joint angles a task or its study gives on top of
it, then moved out of collision when the layout overlaps it
(:func:`kinematics.planning.start.free_start`, moving only the upper body's joints).

A start is given as a mapping ``{joint name: angle [rad]}``, e.g.
``Task(..., start={"right_elbow_flexion": 1.2})``; the joints it does not name keep the rest
posture's angles. A task's start wins over its study's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from kinematics.errors import check_finite_number, fail
from kinematics.model import ArticulatedModel, Mannequin
from kinematics.planning.contracts import ScreeningChecker
from kinematics.planning.start import StartFit, free_start

# The joints a colliding start may move: the upper body (the legs sit or stand as the posture
# says; a body whose legs collide does not fit).
START_GROUPS = ("spine", "neck", "right_arm", "left_arm")
_ALLOWED = "a mapping {joint name: angle [rad]}, e.g. {'right_elbow_flexion': 1.2}, or None (the rest posture)"


def check_start(field_name: str, value: object) -> tuple | None:
    """A task's or study's ``start``: None, or {joint name: finite angle [rad]} as a tuple of
    (name, angle) pairs in the given order (hashable and picklable, like the rest of a Task)."""
    if value is None:
        return None
    if isinstance(value, tuple) and all(isinstance(p, tuple) and len(p) == 2 for p in value):
        value = dict(value)                 # already checked once (dataclasses.replace)
    if not isinstance(value, Mapping) or not value:
        raise fail(field_name, value, _ALLOWED)
    out = []
    for name, angle in value.items():
        if not isinstance(name, str) or not name:
            raise fail(field_name, name, _ALLOWED)
        out.append((name, check_finite_number(f"{field_name}[{name!r}]", angle)))
    return tuple(out)


def check_start_joints(field_name: str, start: tuple | None, members: Sequence[ArticulatedModel]) -> None:
    """Every joint a start names exists in every member, each angle within that joint's limits:
    InputError naming the joint and the allowed names or range otherwise (when the study is made)."""
    if start is None:
        return
    for model in members:
        tree = model.tree
        for name, angle in start:
            if name not in tree.names:
                raise fail(field_name, name, "allowed joint names: " + ", ".join(tree.names))
            lo, hi = tree.qlim[tree.index(name)] + 0.0        # + 0.0: no "-0" in the message
            if not lo <= angle <= hi:
                raise fail(f"{field_name}[{name!r}]", angle,
                           f"allowed: {lo:.4f} to {hi:.4f} rad ({math.degrees(lo):.0f} to {math.degrees(hi):.0f} deg)")


def requested_start(model: ArticulatedModel, start: tuple | None) -> np.ndarray:
    """The start asked for: the model's rest posture with the joints of ``start`` set; (n,)."""
    q = np.array(model.q_home, dtype=float)
    for name, angle in start or ():
        q[model.tree.index(name)] = angle
    return q


def start_joints(model: ArticulatedModel, active: Sequence[int]) -> tuple:
    """The joints a colliding start may move: a mannequin's upper body, else the task's active ones."""
    if isinstance(model, Mannequin):
        return model.joints([g for g in START_GROUPS if g in model.groups])
    return tuple(active)


def case_start(model: ArticulatedModel, checker: ScreeningChecker, start: tuple | None,
               active: Sequence[int]) -> StartFit:
    """The start of one case: the requested start, moved out of collision if it must be."""
    return free_start(model, checker, requested_start(model, start), start_joints(model, active))


def held_joints(model: ArticulatedModel, active: Sequence[int], fit: StartFit) -> tuple:
    """The joints a held posture is predicted over: the task's, and the whole of each body
    group (e.g. the idle arm) the free start moved, which would otherwise be scored where the
    start pushed it out of the layout rather than where the person would rest it."""
    moved = set(np.flatnonzero(fit.q != fit.requested).tolist())
    groups = getattr(model, "groups", {})
    extra = [j for g in START_GROUPS if g in groups and moved & set(groups[g]) for j in groups[g]]
    return tuple(sorted(set(active) | set(extra)))
