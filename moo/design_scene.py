"""A design's scene: built by the study's builder, its targets checked against the hand and
resolved for each person.

A target given as a point is where the grip centre goes; one given as a contact
(``Scene.add_contact``) is a point on a surface, and each person's grip centre stands off it by
their own hand (``kinematics.model.hand.grip_standoff``). A point target nearer an obstacle
than the hand's clearance cannot be reached without the hand passing into the obstacle: that is
the study's mistake, an InputError when the study is loaded or run (:func:`check_targets`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import fcl
import numpy as np

from kinematics.errors import InputError, check_finite_array, fail
from kinematics.model import Anthropometry, ArticulatedModel, Mannequin
from kinematics.model.hand import approach_standoff, grip_standoff, hand_clearance
from kinematics.scene import Scene

if TYPE_CHECKING:
    from moo.study import Study

__all__ = ["approach_point", "build_scene", "check_targets", "reach_point", "scene_point"]


def build_scene(study: Study, design: dict) -> Scene:
    """The study's scene for a design; a builder's own failure becomes an InputError naming it."""
    name = getattr(study.build_scene, "__name__", repr(study.build_scene))
    try:
        scene = study.build_scene(design)
    except InputError:
        raise
    except Exception as exc:      # the user's code: say whose and what, keep the cause chained
        raise InputError(f"build_scene={name}: raised {type(exc).__name__}: {exc}") from exc
    if not isinstance(scene, Scene):
        raise fail("build_scene", name, f"must return a kinematics.scene.Scene, not {type(scene).__name__}")
    return scene


def scene_point(scene: Scene, ref: Any, what: str) -> np.ndarray:
    """A task's target or gaze as a point [m]: a scene target's position (a contact's point on
    its surface), or the point given."""
    if isinstance(ref, str):
        return scene.target(ref).position
    return check_finite_array(what, ref, (3,))


def _off_surface(scene: Scene, ref: Any, model: ArticulatedModel, what: str,
                 standoff: Callable[[Anthropometry, str], float]) -> np.ndarray:
    """A contact target's point moved off its surface by ``standoff(anthropometry, touch)`` for
    a mannequin; any other target, or a robot, the point itself."""
    p = scene_point(scene, ref, what)
    contact = scene.target(ref).contact if isinstance(ref, str) else None
    if contact is None or not isinstance(model, Mannequin):
        return p
    return p + standoff(model.anthropometry, contact.touch) * np.asarray(contact.normal)


def reach_point(scene: Scene, ref: Any, model: ArticulatedModel, what: str) -> np.ndarray:
    """Where a task's effector must go for this person [m]: a contact target's point moved off
    its surface by the person's grip standoff (a mannequin's hand), else the point itself."""
    return _off_surface(scene, ref, model, what, grip_standoff)


def approach_point(scene: Scene, ref: Any, model: ArticulatedModel, what: str) -> np.ndarray:
    """Where the planner takes a task's effector for this person [m]: a palm contact's point
    moved off its surface by the person's approach standoff (half the hand's breadth: the palm
    flat or the hand on its edge both fit, so a planner that does not steer the hand's roll gets
    there; a fingertip contact's is its grip standoff), else the point itself. The held posture
    then lays the palm on it."""
    return _off_surface(scene, ref, model, what, approach_standoff)


def _inside(scene: Scene, point: np.ndarray, radius: float) -> str | None:
    """The first obstacle a ball of ``radius`` about ``point`` overlaps, else None."""
    ball = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform(np.asarray(point, float)))
    owners = scene.fcl_owners
    for k, obj in enumerate(scene.fcl_objects()):
        if fcl.collide(ball, obj, fcl.CollisionRequest(), fcl.CollisionResult()):
            return scene.obstacles[owners[k]].name
    return None


def check_targets(study: Study) -> None:
    """InputError when a hand task's point target, in the scene of the design space's centre,
    lies within some person's hand clearance (half the hand's thickness) of an obstacle: no
    posture puts the grip centre there without the hand inside it.

    A builder that fails at the centre is left to the evaluation, which reports it per design.
    """
    hand_tasks = [t for t in study.tasks if isinstance(t.target, (str, tuple)) and t.effector.endswith("_hand")]
    people = [m for m in study.members if isinstance(m, Mannequin)]
    if not hand_tasks or not people:
        return
    try:
        scene = build_scene(study, study.space.decode(study.space.centre()))
    except InputError:
        return
    widest = max(people, key=lambda m: hand_clearance(m.anthropometry))
    clearance = hand_clearance(widest.anthropometry)
    for task in hand_tasks:
        field = f"task {task.name!r}.target"
        if isinstance(task.target, str) and scene.target(task.target).contact is not None:
            continue
        point = scene_point(scene, task.target, field)
        obstacle = _inside(scene, point, clearance)
        if obstacle is not None:
            raise fail(field, task.target,
                       f"the grip centre {np.round(point, 4).tolist()} lies within {clearance:.4f} m (half "
                       f"{widest.label}'s hand thickness) of obstacle {obstacle!r}, so the hand would pass into "
                       "it; give the point the hand touches with Scene.add_contact(name, point, normal, "
                       "touch='palm' or 'fingertip'), or move the grip centre off the surface")
