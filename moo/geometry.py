"""The viewer's geometry as plain numpy: a scene's obstacles and a model's shapes as triangle
meshes, and where each shape is at a posture. Knows nothing of the server (``moo.view.app``)
so that it is tested without one.

A model's shapes are meshed once in a frame of their own (:func:`shape_mesh`) and placed at
each frame of a trajectory by a pose (:func:`shape_poses`): playing a trajectory sends poses,
not triangles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from kinematics.model import ArticulatedModel, Box, Capsule
from kinematics.scene import Scene

SEGMENT_COUNT = (16, 16)     # a capsule's tessellation (around, along): a person is many capsules


@dataclass(frozen=True)
class Mesh:
    """A named triangle mesh: vertices (V, 3) float [m], faces (F, 3) int."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds (min row, max row) [m]."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])


def transform(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 3) moved by a pose (4, 4)."""
    return points @ pose[:3, :3].T + pose[:3, 3]


def scene_meshes(scene: Scene) -> list[Mesh]:
    """Every obstacle of a scene in the world: boxes, spheres, cylinders, capsules, prisms and
    meshes, each as the triangles of ``Obstacle.local_mesh_data`` moved by its pose."""
    out = []
    for o in scene.obstacles:
        V, F = o.local_mesh_data()
        out.append(Mesh(o.name, transform(o.pose, np.asarray(V, float)), np.asarray(F, np.int64)))
    return out


def shape_mesh(shape: Capsule | Box) -> Mesh:
    """A model's shape in its own frame: a capsule along z about its centre, a box about its
    centre (:func:`shape_poses` places it)."""
    if isinstance(shape, Capsule):
        length = float(np.linalg.norm(shape.p1 - shape.p0))
        if length < 1e-9:
            m = trimesh.creation.icosphere(subdivisions=2, radius=shape.radius)
        else:
            m = trimesh.creation.capsule(height=length, radius=shape.radius, count=list(SEGMENT_COUNT))
    else:
        m = trimesh.creation.box(extents=2.0 * np.asarray(shape.half_extents))
    return Mesh(shape.name, np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))


def _frames_along(axes: np.ndarray) -> np.ndarray:
    """Rotations (S, 3, 3) whose z columns are the unit vectors along ``axes`` (S, 3)."""
    n = np.linalg.norm(axes, axis=1, keepdims=True)
    w = np.where(n > 1e-12, axes / np.where(n > 1e-12, n, 1.0), [0.0, 0.0, 1.0])
    u = np.cross(w, np.where(np.abs(w[:, :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.stack([u, np.cross(w, u), w], axis=-1)


def shape_poses(model: ArticulatedModel, q: np.ndarray) -> np.ndarray:
    """(S, 4, 4) world pose of each of the model's shapes (``model.body.shapes`` order) at
    posture q (n,) [rad], in the frames of :func:`shape_mesh`; the capsules all at once (a
    viewer places every person's shapes at every frame it plays)."""
    T = model.fk(np.asarray(q, float))
    shapes = model.body.shapes
    poses = np.tile(np.eye(4), (len(shapes), 1, 1))
    capsules = [k for k, shape in enumerate(shapes) if isinstance(shape, Capsule)]
    if capsules:
        F = T[0, [shapes[k].frame for k in capsules]]                          # (C, 4, 4)
        p0, p1 = (np.einsum("cij,cj->ci", F[:, :3, :3], np.array([getattr(shapes[k], end) for k in capsules]))
                  + F[:, :3, 3] for end in ("p0", "p1"))
        poses[capsules, :3, :3] = _frames_along(p1 - p0)
        poses[capsules, :3, 3] = (p0 + p1) / 2
    for k, shape in enumerate(shapes):
        if not isinstance(shape, Capsule):
            poses[k] = shape.world_pose(T)[0]
    return poses


def body_meshes(model: ArticulatedModel, q: np.ndarray) -> list[Mesh]:
    """The model's shapes in the world at posture q (n,) [rad]."""
    return [Mesh(m.name, transform(pose, m.vertices), m.faces)
            for m, pose in zip((shape_mesh(s) for s in model.body.shapes), shape_poses(model, q), strict=True)]


def effector_trace(model: ArticulatedModel, path: np.ndarray, effector: str) -> np.ndarray:
    """(M, 3) the effector's positions along a trajectory of postures (M, n) [m]."""
    return model.effector(effector).position(model.fk(np.asarray(path, float)))


def eye_point(model: ArticulatedModel, q: np.ndarray) -> np.ndarray | None:
    """(3,) where the model's eyes are at posture q [m], or None for a model without eyes."""
    if "eyes" not in model.effectors:
        return None
    return model.effector("eyes").position(model.fk(np.asarray(q, float)))[0]


def wxyz(rotation: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (3, 3) (Shepperd's method)."""
    R = np.asarray(rotation, float)
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 1e-300))
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)
