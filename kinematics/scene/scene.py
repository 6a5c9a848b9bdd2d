"""The environment a body moves in: obstacles (primitives, planar prisms, meshes) and named targets.

A :class:`Scene` holds plain, picklable data. Each obstacle is a frozen :class:`Obstacle` with its
geometry in its own frame, a world pose and a world axis-aligned bounding box. python-fcl objects
cannot be pickled, so :meth:`Scene.fcl_objects` builds them on first use in each process, caches
them on the instance and leaves them out of the pickle.

Geometry conventions (all lengths in metres, every frame right-handed), by :class:`ObstacleKind`:

* ``box``: full side lengths ``size`` (3,) along the pose's x, y, z, centred on the pose origin.
* ``sphere``: ``radius`` about the pose origin.
* ``cylinder``: ``radius`` and full ``height`` along the pose's z, centred on the pose origin.
* ``capsule``: the points within ``radius`` of a segment of ``length`` along the pose's z,
  centred on the pose origin (``length`` is the distance between the cap centres).
* ``prism``: a simple planar polygon (K, 2) in the pose's x-y plane (convex or not) extruded from
  ``z0`` to ``z1``. It is a solid: FCL sees it as one or more convex pieces (``fcl.Convex``), see
  :mod:`kinematics.scene.polygon`.
* ``mesh``: a triangle mesh (vertices (V, 3) in the obstacle frame, faces (F, 3)). FCL sees a mesh
  as a triangle soup (``fcl.BVHModel``), i.e. as a *surface*: a shape wholly inside a closed mesh
  that touches none of its triangles is not in collision. Use primitives or prisms for solids.
"""

from __future__ import annotations

import enum
import functools
import hashlib
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_choice, check_finite_array, check_finite_number, fail, frozen_array
from kinematics.frozen import DerivedCache, FrozenMap
from kinematics.model.hand import TOUCHES
from kinematics.scene.meshes import mesh_arrays, read_mesh_file
from kinematics.scene.polygon import clean_polygon, convex_pieces, convex_prism_faces, ear_clip, extrude, prism_mesh


class ObstacleKind(str, enum.Enum):
    """The kinds of obstacle. A member equals its value (``ObstacleKind.BOX == "box"``) and prints
    as it."""

    BOX = "box"
    SPHERE = "sphere"
    CYLINDER = "cylinder"
    CAPSULE = "capsule"
    PRISM = "prism"
    MESH = "mesh"

    __str__ = str.__str__
    __format__ = str.__format__


KINDS = tuple(k.value for k in ObstacleKind)    # 0.1's kinematics.scene.KINDS (deprecated: use ObstacleKind)

# Rigid poses must be orthonormal with det +1 to this tolerance: cedo's choice, the one
# kinematics.model.mdh uses (far above rounding of a composed pose, far below any real skew).
POSE_TOLERANCE = 1e-9


# --------------------------------------------------------------------------- small helpers
def _is_rigid(M: np.ndarray) -> bool:
    """Whether a finite (4, 4) M is rigid to POSE_TOLERANCE: R^T R = I, det R = 1, last row
    0 0 0 1 (in plain floats: a scene builder checks a dozen poses a design)."""
    (a, b, c, _), (d, e, f, _), (g, h, i, _), last = M.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    gram = (a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0,
            a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    return (max(map(abs, gram)) <= POSE_TOLERANCE and abs(det - 1.0) <= POSE_TOLERANCE
            and last == [0.0, 0.0, 0.0, 1.0])


def _check_pose(field_name: str, pose) -> np.ndarray:
    """A rigid (4, 4) pose, identity for None; returned read-only."""
    if pose is None:
        return frozen_array(np.eye(4))
    M = check_finite_array(field_name, pose, (4, 4))
    if not _is_rigid(M):
        raise fail(field_name, M.round(6).tolist(),
                   "expected a rigid (4, 4) pose: orthonormal rotation with det +1 (to 1e-9), "
                   "last row 0 0 0 1")
    return frozen_array(M)


def _check_rotation(field_name: str, R) -> np.ndarray:
    R = check_finite_array(field_name, R, (3, 3))
    if np.abs(R.T @ R - np.eye(3)).max() > POSE_TOLERANCE or abs(np.linalg.det(R) - 1.0) > POSE_TOLERANCE:
        raise fail(field_name, R.round(6).tolist(),
                   "expected a rotation matrix: orthonormal with det +1 (to 1e-9)")
    return frozen_array(R)


def _check_name(field_name: str, name, taken: Mapping[str, Any], what: str) -> str:
    if not isinstance(name, str) or not name:
        raise fail(field_name, name, "expected a non-empty string")
    if name in taken:
        raise fail(field_name, name, f"{what} names must be unique; taken: {', '.join(taken)}")
    return name


def _positive(field_name: str, value) -> float:
    return check_finite_number(field_name, value, low=0.0, low_open=True)


def _transform_points(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


# --------------------------------------------------------------------------- data
@dataclass(frozen=True, eq=False)
class Contact:
    """How a hand meets a surface at a target (:meth:`Scene.add_contact`).

    normal : (3,) float, the surface's outward unit normal at the target
    touch : "palm" or "fingertip" (``kinematics.model.hand.TOUCHES``), the part of the hand on it
    """

    normal: np.ndarray
    touch: str


@dataclass(frozen=True, eq=False)
class Target:
    """A named point to reach or look at, optionally with a frame.

    position : (3,) float, world position [m]
    rotation : (3, 3) float or None, world orientation of the target frame
    contact : Contact or None; when given, ``position`` is a point on a surface, and a hand's
        grip centre goes to its own standoff off it (``kinematics.model.hand.grip_standoff``)
    """

    name: str
    position: np.ndarray
    rotation: np.ndarray | None = None
    contact: Contact | None = None

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) world pose (identity rotation when the target has none)."""
        M = np.eye(4)
        if self.rotation is not None:
            M[:3, :3] = self.rotation
        M[:3, 3] = self.position
        return M


@dataclass(frozen=True, eq=False)
class Obstacle(DerivedCache):
    """One obstacle: plain numpy data, picklable.

    Attributes
    ----------
    name : str
    kind : ObstacleKind
    geometry : mapping, in the obstacle's own frame [m]:
        box ``size`` (3,) full side lengths; sphere ``radius``; cylinder ``radius``, ``height``;
        capsule ``radius``, ``length``; prism ``polygon`` (K, 2) counter-clockwise, ``z`` (2,),
        ``triangles`` (K-2, 3) and ``pieces`` (tuple of index arrays into ``polygon``, each a
        convex counter-clockwise ring); mesh ``vertices`` (V, 3), ``faces`` (F, 3) int.
    pose : (4, 4) float, world pose of the obstacle frame
    aabb : (2, 3) float, world axis-aligned bounding box (min row, max row) [m]
    """

    name: str
    kind: ObstacleKind
    geometry: FrozenMap
    pose: np.ndarray
    aabb: np.ndarray

    # ----------------------------------------------------------------- plain geometry
    def local_mesh_data(self) -> tuple[np.ndarray, np.ndarray]:
        """(vertices (V, 3), faces (F, 3)) in the obstacle frame; primitives are tessellated."""
        g = self.geometry
        match self.kind:
            case ObstacleKind.MESH:
                return np.array(g["vertices"]), np.array(g["faces"])
            case ObstacleKind.PRISM:
                return prism_mesh(g["polygon"], g["triangles"], g["z"][0], g["z"][1])
            case ObstacleKind.BOX:
                sizes = tuple(float(v) for v in g["size"])
            case ObstacleKind.SPHERE:
                sizes = (float(g["radius"]),)
            case ObstacleKind.CYLINDER:
                sizes = (float(g["radius"]), float(g["height"]))
            case ObstacleKind.CAPSULE:
                sizes = (float(g["length"]), float(g["radius"]))
        V, F = _tessellation(self.kind, sizes)
        return V.copy(), F.copy()

    def mesh(self) -> Any:
        """A ``trimesh.Trimesh`` of the obstacle in the world (primitives tessellated)."""
        import trimesh

        V, F = self.local_mesh_data()
        return trimesh.Trimesh(_transform_points(self.pose, V), F, process=False)

    def part_aabbs(self) -> np.ndarray:
        """World AABBs of the parts FCL sees (one per :meth:`fcl_objects` entry); (P, 2, 3) [m]."""
        if self.kind != ObstacleKind.PRISM:
            return self.aabb[None].copy()
        g = self.geometry
        out = []
        for ring in g["pieces"]:
            W = _transform_points(self.pose, extrude(g["polygon"][ring], g["z"][0], g["z"][1]))
            out.append([W.min(axis=0), W.max(axis=0)])
        return np.array(out)

    def fcl_objects(self) -> list:
        """Fresh ``fcl.CollisionObject`` s in world pose: one, or one per convex piece of a prism (a
        mesh's BVH, only ever read, is shared by the obstacles of the same mesh: ``_mesh_bvh``)."""
        import fcl

        g = self.geometry
        match self.kind:
            case ObstacleKind.BOX:
                geoms = [fcl.Box(*map(float, g["size"]))]
            case ObstacleKind.SPHERE:
                geoms = [fcl.Sphere(float(g["radius"]))]
            case ObstacleKind.CYLINDER:
                geoms = [fcl.Cylinder(float(g["radius"]), float(g["height"]))]
            case ObstacleKind.CAPSULE:
                geoms = [fcl.Capsule(float(g["radius"]), float(g["length"]))]
            case ObstacleKind.MESH:
                geoms = [_mesh_bvh(np.asarray(g["vertices"], float), np.asarray(g["faces"], np.int64))]
            case ObstacleKind.PRISM:
                z0, z1 = float(g["z"][0]), float(g["z"][1])
                geoms = [fcl.Convex(extrude(g["polygon"][ring], z0, z1), len(ring) + 2, convex_prism_faces(len(ring)))
                         for ring in g["pieces"]]
        tf = fcl.Transform(np.array(self.pose[:3, :3]), np.array(self.pose[:3, 3]))
        return [fcl.CollisionObject(geom, tf) for geom in geoms]


# The BVHs of the meshes last built, by their local vertices and faces: a study places the same
# mesh files in every design, and only the pose (the CollisionObject's transform) differs. A
# BVH is only read by FCL, so CollisionObjects share it.
_BVHS: dict = {}
_MAX_BVHS = 16


def _mesh_bvh(V: np.ndarray, F: np.ndarray) -> Any:
    """An ``fcl.BVHModel`` of the mesh (V, 3), (F, 3) in its own frame, built once per content."""
    import fcl

    digest = hashlib.blake2b(V.tobytes(), digest_size=16)     # a digest, not the bytes: a big mesh's
    digest.update(F.tobytes())                                # key stays small
    key = (V.shape, F.shape, digest.digest())
    bvh = _BVHS.pop(key, None)
    if bvh is None:
        bvh = fcl.BVHModel()
        bvh.beginModel(len(F), len(V))
        bvh.addSubModel(V, F)
        bvh.endModel()
    _BVHS[key] = bvh                                   # the newest last; the oldest goes first
    while len(_BVHS) > _MAX_BVHS:
        del _BVHS[next(iter(_BVHS))]
    return bvh


@functools.lru_cache(maxsize=64)
def _tessellation(kind: ObstacleKind, sizes: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a primitive of these sizes in its own frame, built once per sizes (a
    study's designs move the same parts); the cached arrays are never handed out, only copies.

    The tessellations are for drawing, plots and the surfaces to see: within 2 mm of the exact
    shape at the sizes of a workplace (cedo's choice; the tests check the AABB to 2 mm).
    """
    import trimesh

    match kind:
        case ObstacleKind.BOX:
            m = trimesh.creation.box(extents=np.array(sizes))
        case ObstacleKind.SPHERE:
            m = trimesh.creation.icosphere(subdivisions=3, radius=sizes[0])
        case ObstacleKind.CYLINDER:
            m = trimesh.creation.cylinder(radius=sizes[0], height=sizes[1], sections=48)
        case ObstacleKind.CAPSULE:
            m = trimesh.creation.capsule(height=sizes[0], radius=sizes[1], count=[32, 32])
    return np.array(m.vertices), np.array(m.faces)


def _primitive_aabb(kind: ObstacleKind, geometry: Mapping, pose: np.ndarray) -> np.ndarray:
    """World AABB (2, 3) of a box, sphere, cylinder or capsule [m]."""
    R, c = pose[:3, :3], pose[:3, 3]
    match kind:
        case ObstacleKind.BOX:
            e = np.abs(R) @ (np.asarray(geometry["size"]) / 2)
        case ObstacleKind.SPHERE:
            e = np.full(3, geometry["radius"])
        case ObstacleKind.CYLINDER:
            a = R[:, 2]
            e = np.abs(a) * geometry["height"] / 2 + geometry["radius"] * np.sqrt(np.clip(1 - a * a, 0, 1))
        case ObstacleKind.CAPSULE:
            e = np.abs(R[:, 2]) * geometry["length"] / 2 + geometry["radius"]
    return np.array([c - e, c + e])


# --------------------------------------------------------------------------- the scene
class Scene(DerivedCache):
    """Obstacles and named targets in the world frame (x forward, y left, z up; metres).

    Every ``add_*`` method validates its input, raises :class:`InputError` naming the bad field,
    and returns the scene, so calls chain::

        scene = Scene("bay").add_box("table", (1.2, 0.8, 0.05), pose).add_target("filter", (0.5, 0, 1.1))

    Parameters
    ----------
    name : str
        A label.
    """

    def __init__(self, name: str = "") -> None:
        if not isinstance(name, str):
            raise fail("Scene.name", name, "expected a string")
        self.name = name
        self._obstacles: dict[str, Obstacle] = {}
        self._targets: dict[str, Target] = {}
        self._fcl: list | None = None

    # ----------------------------------------------------------------- pickling
    def __getstate__(self) -> dict:
        state = super().__getstate__()
        state["_fcl"] = None                       # python-fcl objects do not pickle
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def __repr__(self) -> str:
        return f"Scene({self.name!r}, obstacles={list(self._obstacles)}, targets={list(self._targets)})"

    # ----------------------------------------------------------------- obstacles
    def _add(self, name: str, kind: ObstacleKind, geometry: dict, pose: np.ndarray, aabb: np.ndarray) -> Scene:
        for key, value in geometry.items():
            if isinstance(value, np.ndarray):
                geometry[key] = frozen_array(value)
        aabb = frozen_array(aabb)
        self._obstacles[name] = Obstacle(name, kind, FrozenMap(geometry), pose, aabb)
        self._fcl = None
        return self

    def _add_primitive(self, name: str, kind: ObstacleKind, geometry: dict, pose: np.ndarray) -> Scene:
        return self._add(name, kind, geometry, pose, _primitive_aabb(kind, geometry, pose))

    def add_box(self, name: str, size: ArrayLike, pose: ArrayLike | None = None) -> Scene:
        """A box of full side lengths ``size`` (3,) [m], each > 0, centred on ``pose`` (4, 4)."""
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        size = check_finite_array(f"{name}.size", size, (3,))
        if np.any(size <= 0):
            raise fail(f"{name}.size", size.tolist(), "every side length must be > 0 [m]")
        pose = _check_pose(f"{name}.pose", pose)
        geometry = {"size": size.copy()}
        return self._add_primitive(name, ObstacleKind.BOX, geometry, pose)

    def add_sphere(self, name: str, radius: float, center: ArrayLike | None = None, *,
                   pose: ArrayLike | None = None) -> Scene:
        """A sphere of ``radius`` [m] > 0 about ``center`` (3,) [m] or the origin of ``pose``
        (4, 4); give one of them (neither: the world origin)."""
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        radius = _positive(f"{name}.radius", radius)
        if center is not None and pose is not None:
            raise fail(f"{name}.center", center, "give either center or pose, not both")
        if center is not None:
            M = np.eye(4)
            M[:3, 3] = check_finite_array(f"{name}.center", center, (3,))
            pose = frozen_array(M)
        else:
            pose = _check_pose(f"{name}.pose", pose)
        geometry = {"radius": radius}
        return self._add_primitive(name, ObstacleKind.SPHERE, geometry, pose)

    def add_cylinder(self, name: str, radius: float, height: float, pose: ArrayLike | None = None) -> Scene:
        """A solid cylinder of ``radius`` and full ``height`` [m] (both > 0) along the z axis of
        ``pose`` (4, 4), centred on its origin."""
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        geometry = {"radius": _positive(f"{name}.radius", radius), "height": _positive(f"{name}.height", height)}
        pose = _check_pose(f"{name}.pose", pose)
        return self._add_primitive(name, ObstacleKind.CYLINDER, geometry, pose)

    def add_capsule(self, name: str, radius: float, length: float, pose: ArrayLike | None = None) -> Scene:
        """A capsule: the points within ``radius`` [m] > 0 of a segment of ``length`` [m] > 0
        (between the cap centres) along the z axis of ``pose`` (4, 4), centred on its origin."""
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        geometry = {"radius": _positive(f"{name}.radius", radius), "length": _positive(f"{name}.length", length)}
        pose = _check_pose(f"{name}.pose", pose)
        return self._add_primitive(name, ObstacleKind.CAPSULE, geometry, pose)

    def add_prism(self, name: str, polygon: ArrayLike, z: ArrayLike = (-0.5, 0.5),
                  pose: ArrayLike | None = None) -> Scene:
        """A solid prism: a simple polygon in the x-y plane of ``pose`` extruded along its z.

        Parameters
        ----------
        name : str
        polygon : (K, 2) float
            Vertices in order, either orientation, convex or not, not self-intersecting [m].
        z : (float, float)
            Extrusion from z0 to z1, z0 < z1 [m], in the pose frame. For the planar RRR robot
            (links of thickness 0.02 about z = 0) any z0 < -0.01 < 0.01 < z1 spans the links.
        pose : (4, 4) float, optional
        """
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        P = clean_polygon(f"{name}.polygon", polygon)
        zz = check_finite_array(f"{name}.z", z, (2,))
        if not zz[0] < zz[1]:
            raise fail(f"{name}.z", zz.tolist(), "expected (z0, z1) with z0 < z1 [m]")
        pose = _check_pose(f"{name}.pose", pose)
        triangles = ear_clip(P)
        pieces = tuple(frozen_array(np.array(r, dtype=np.int64)) for r in convex_pieces(P, triangles))
        V = extrude(P, zz[0], zz[1])
        W = _transform_points(pose, V)
        geometry = {"polygon": P, "z": zz.copy(), "triangles": np.array(triangles, dtype=np.int64),
                    "pieces": pieces}
        return self._add(name, ObstacleKind.PRISM, geometry, pose, np.array([W.min(axis=0), W.max(axis=0)]))

    def add_mesh(self, name: str, mesh: Any, pose: ArrayLike | None = None) -> Scene:
        """A triangle mesh, placed by ``pose`` (4, 4) (its vertices are in the obstacle frame).

        Parameters
        ----------
        mesh : trimesh.Trimesh, trimesh.Scene (its geometry is concatenated in the scene's
            frame) or a pair (vertices (V, 3) [m], faces (F, 3) int)

        FCL treats the mesh as a surface (see the module docstring).
        """
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        V, F = mesh_arrays(f"{name}.mesh", mesh)
        return self._add_mesh_arrays(name, V, F, pose)

    def _add_mesh_arrays(self, name: str, V: np.ndarray, F: np.ndarray, pose) -> Scene:
        pose = _check_pose(f"{name}.pose", pose)
        W = _transform_points(pose, V)
        geometry = {"vertices": V.copy(), "faces": F.copy()}
        return self._add(name, ObstacleKind.MESH, geometry, pose, np.array([W.min(axis=0), W.max(axis=0)]))

    def add_mesh_file(self, name: str, path: str | os.PathLike, pose: ArrayLike | None = None,
                      scale: float = 1.0, up: str = "z") -> Scene:
        """A mesh read from a CAD file: STL, OBJ, PLY, OFF, GLB/glTF (through trimesh), 3DS,
        COLLADA .dae, FBX (through assimp).

        Scene files are flattened into one mesh with their node transforms applied. The vertices
        are stored in the obstacle, so the scene pickles without the file.

        A relative ``path`` is relative to the file of the code that calls this method (the
        study file, as paths in a document are relative to the document), so a study finds its
        meshes from any working directory and on any worker; code without a file (the
        interactive prompt, ``python -c``) resolves it against the working directory.

        Parameters
        ----------
        path : str or os.PathLike
        pose : (4, 4) float, optional, placing the file's frame in the world
        scale : float > 0, multiplies the file's coordinates (e.g. 0.001 for millimetres)
        up : "z" (default: the file is Z-up, as cedo) or "y" (the model was drawn with +Y up,
            as glTF and many modelling tools are: it is turned so that +Y becomes +Z). A COLLADA
            file's own ``<unit>`` and ``<up_axis>`` and a 3DS file's Z-up are honoured before.

        Raises
        ------
        InputError
            The file is missing, not a file, of a format cedo cannot read, unreadable, corrupt,
            or holds no triangles; the message names the file.
        """
        name = _check_name("obstacle name", name, self._obstacles, "obstacle")
        scale = _positive(f"{name}.scale", scale)
        V, F = read_mesh_file(f"{name}.path", _beside_caller(path, sys._getframe(1)), up=up)
        return self._add_mesh_arrays(name, V * scale, F, pose)

    # ----------------------------------------------------------------- targets
    def add_target(self, name: str, position: ArrayLike, rotation: ArrayLike | None = None) -> Scene:
        """A named target point, optionally with a frame.

        Parameters
        ----------
        name : str, unique among targets (obstacles have their own names)
        position : (3,) float [m], or a (4, 4) rigid pose (then ``rotation`` must be None and
            the pose's rotation is the target's frame)
        rotation : (3, 3) rotation, or (4, 4) rigid pose whose translation is zero or equal to
            ``position``; None for a point without a frame
        """
        name = _check_name("target name", name, self._targets, "target")
        P = check_finite_array(f"target {name!r}.position", position)
        R = None
        if P.shape == (4, 4):
            if rotation is not None:
                raise fail(f"target {name!r}.rotation", rotation, "give no rotation when position is a (4, 4) pose")
            M = _check_pose(f"target {name!r}.position", P)
            p, R = M[:3, 3], M[:3, :3]
        elif P.shape == (3,):
            p = P
        else:
            raise fail(f"target {name!r}.position", f"array of shape {P.shape}", "expected (3,) [m] or a (4, 4) pose")
        if rotation is not None:
            Rin = check_finite_array(f"target {name!r}.rotation", rotation)
            if Rin.shape == (4, 4):
                M = _check_pose(f"target {name!r}.rotation", Rin)
                t = M[:3, 3]
                # "equal to the position" up to rounding of a pose composed by the caller
                if np.abs(t).max() > 0 and np.abs(t - p).max() > 1e-12:
                    raise fail(f"target {name!r}.rotation", Rin.round(6).tolist(),
                               "a (4, 4) rotation must have zero translation or the target's position")
                R = M[:3, :3]
            elif Rin.shape == (3, 3):
                R = Rin
            else:
                raise fail(f"target {name!r}.rotation", f"array of shape {Rin.shape}", "expected (3, 3) or (4, 4)")
            R = _check_rotation(f"target {name!r}.rotation", R)
        self._targets[name] = Target(name, frozen_array(p), None if R is None else frozen_array(R))
        return self

    def add_contact(self, name: str, point: ArrayLike, normal: ArrayLike = (0.0, 0.0, 1.0), *,
                    touch: str = "palm") -> Scene:
        """A named target on a surface the hand touches: where the palm or a fingertip goes.

        The grip centre is placed off the surface for each person, by their own hand
        (``kinematics.model.hand.grip_standoff``): the palm's half thickness, or the grip
        centre to the fingertip, plus a few millimetres. So the study gives where the hand
        touches, not a palm offset.

        Parameters
        ----------
        name : str, unique among targets
        point : (3,) float, the point touched on the surface [m]
        normal : (3,) float, the surface's outward normal there (normalised here); default up,
            a hand resting on a top face
        touch : "palm" (flat on it: a mouse, keys, a box's side) or "fingertip" (pointing into
            it: a button, a touch screen)
        """
        name = _check_name("target name", name, self._targets, "target")
        p = check_finite_array(f"target {name!r}.point", point, (3,))
        n = check_finite_array(f"target {name!r}.normal", normal, (3,))
        if np.linalg.norm(n) < 1e-9:
            raise fail(f"target {name!r}.normal", n.tolist(), "expected a non-zero direction")
        check_choice(f"target {name!r}.touch", touch, TOUCHES)
        contact = Contact(frozen_array(n / np.linalg.norm(n)), touch)
        self._targets[name] = Target(name, frozen_array(p), None, contact)
        return self

    def target(self, name: str) -> Target:
        """The target called ``name``; InputError listing the targets otherwise."""
        try:
            return self._targets[name]
        except (KeyError, TypeError):
            raise fail("target", name, "allowed: " + (", ".join(self._targets) or "(the scene has no targets)")) \
                from None

    @property
    def targets(self) -> FrozenMap:
        """name -> Target, in insertion order (a read-only copy)."""
        return FrozenMap(self._targets)

    # ----------------------------------------------------------------- queries
    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles in insertion order."""
        return tuple(self._obstacles.values())

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name``; InputError listing the obstacles otherwise."""
        try:
            return self._obstacles[name]
        except (KeyError, TypeError):
            raise fail("obstacle", name,
                       "allowed: " + (", ".join(self._obstacles) or "(the scene has no obstacles)")) from None

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) world AABB of all obstacles (min row, max row) [m]; InputError when there are none."""
        if not self._obstacles:
            raise fail("scene.bounds", self.name, "the scene has no obstacles")
        boxes = np.array([o.aabb for o in self._obstacles.values()])
        return np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])

    def meshes(self) -> list[tuple[str, Any]]:
        """[(name, trimesh.Trimesh in the world)] for every obstacle, for plotting."""
        return [(o.name, o.mesh()) for o in self._obstacles.values()]

    @property
    def fcl_owners(self) -> tuple[int, ...]:
        """The obstacle index of each entry of :meth:`fcl_objects` (a prism may give several)."""
        out: list[int] = []
        for i, o in enumerate(self._obstacles.values()):
            out += [i] * (len(o.geometry["pieces"]) if o.kind == ObstacleKind.PRISM else 1)
        return tuple(out)

    def fcl_objects(self) -> list:
        """``fcl.CollisionObject`` s of all obstacles in world pose (see :attr:`fcl_owners`).

        Built on the first call in a process and cached on the scene (not pickled; adding an
        obstacle drops the cache).
        """
        if self._fcl is None:
            self._fcl = [obj for o in self._obstacles.values() for obj in o.fcl_objects()]
        return list(self._fcl)


def _beside_caller(path: Any, frame: Any) -> Any:
    """A relative ``path`` made absolute against the directory of the source file ``frame``
    runs: its module's ``__file__`` (which cloudpickle carries with a function it pickles by
    value, so a study file's scene builder finds its meshes on a worker too; it blanks the code's
    file name), else the code's file name; unchanged when absolute, not a path, or the code has
    no file (the interactive prompt, ``python -c``: the working directory then)."""
    try:
        p = Path(os.fspath(path))
    except TypeError:
        return path             # read_mesh_file names the bad value
    if p.is_absolute():
        return path
    for source in (frame.f_globals.get("__file__"), frame.f_code.co_filename):
        if isinstance(source, str) and os.path.isfile(source):
            return Path(source).resolve().parent / p
    return path
