"""What is derived from an obstacle once and kept while the obstacle lives.

An :class:`~kinematics.scene.scene.Obstacle` is immutable, so its world triangles in chunks (the
compiled kernels' and the ray caster's layout) and its FCL objects are the same every time they
are asked for. A design's scene serves a collision checker per mannequin and a visibility test
per case: building them once per obstacle instead of once per user saves a design's set-up the
BVH builds and the chunk sorts (with the mesh-file and body caches, the maintenance bay's scene
and four checkers went from about 37 ms to 9 ms a design on the 2-core development machine).

The obstacle keeps them (``DerivedCache.derived``: an entry goes with its obstacle, so nothing
outlives the design) in this process only (never pickled: FCL objects do not pickle).
"""

from __future__ import annotations

import numpy as np

from kinematics.scene.collision_kernels import mesh_chunks, mesh_triangles
from kinematics.scene.scene import Obstacle


def mesh_world_chunks(obstacle: Obstacle) -> tuple[np.ndarray, np.ndarray]:
    """``mesh_chunks(mesh_triangles(obstacle))`` of a mesh obstacle, computed once per obstacle.

    Returns (F, 3, 3) world triangles in chunk order and (C, 12) chunks whose first triangle
    counts from 0 (``kinematics.scene.collision_kernels.mesh_chunks``). Shared: never write to
    them (they stay writable because numba compiles a kernel again for read-only arrays).
    """
    return obstacle.derived(("derived.mesh_world_chunks",), lambda: mesh_chunks(mesh_triangles(obstacle)))


def obstacle_fcl_parts(obstacle: Obstacle) -> tuple:
    """The obstacle's ``fcl.CollisionObject`` s (``Obstacle.fcl_objects``), built once per
    obstacle and process. They stay in the obstacle's world pose: a checker only reads them,
    so the checkers of one scene share them."""
    return obstacle.derived(("derived.fcl_parts",), lambda: tuple(obstacle.fcl_objects()))
