"""Scenes and collision: obstacles and named targets (primitives, prisms, meshes from files) and
the one place where a body meets a scene, the :class:`CollisionChecker`. Knows nothing of
planners."""

from kinematics.scene.collision import CollisionChecker, CollisionReport, reference_in_collision
from kinematics.scene.polygon import clean_polygon, convex_pieces
from kinematics.scene.poses import pose
from kinematics.scene.scene import POSE_TOLERANCE, Obstacle, ObstacleKind, Scene, Target

KINDS = tuple(k.value for k in ObstacleKind)    # 0.1's kinematics.scene.KINDS (deprecated: use ObstacleKind)

__all__ = ["CollisionChecker", "CollisionReport", "KINDS", "Obstacle", "ObstacleKind", "POSE_TOLERANCE", "Scene",
           "Target", "clean_polygon", "convex_pieces", "pose", "reference_in_collision"]
