"""Kinematics: the body models (``model``), scenes and collision (``scene``), the planner and its
agents (``planning``) and motion capture (``mocap``). Knows nothing of ergonomics or
optimisation."""

from kinematics.lazy import lazy_names

__all__ = ["Anthropometry", "InputError", "KinematicTree", "MDHJoint", "Mannequin", "Population",
           "mannequin", "planar_robot"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.errors": ("InputError",),
    "kinematics.model": ("Anthropometry", "KinematicTree", "Mannequin", "MDHJoint", "Population", "mannequin",
                         "planar_robot"),
})
