"""Scenes and collision: obstacles and named targets (primitives, prisms, meshes from files) and
the one place where a body meets a scene, the :class:`CollisionChecker`. Knows nothing of
planners."""

from kinematics.lazy import lazy_names

__all__ = ["CollisionChecker", "CollisionReport", "Contact", "KINDS", "Obstacle", "ObstacleKind", "POSE_TOLERANCE",
           "Scene", "Target", "clean_polygon", "convex_pieces", "pose", "reference_in_collision"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.scene.collision": ("CollisionChecker", "CollisionReport", "reference_in_collision"),
    "kinematics.scene.polygon": ("clean_polygon", "convex_pieces"),
    "kinematics.scene.poses": ("pose",),
    "kinematics.scene.scene": ("Contact", "KINDS", "POSE_TOLERANCE", "Obstacle", "ObstacleKind", "Scene", "Target"),
})
