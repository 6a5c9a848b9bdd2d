"""What the eyes must see: an object's surface, as weighted samples built once per design.

A :class:`SightTarget` is S surface points with their outward normals and weights summing to 1.
It is built once per (design, task), never per frame, and is deterministic:

* :func:`point_target`: a point, one sample with no normal (the old point target);
* :func:`rectangle_target`: a flat face (a screen): a regular grid at the centres of
  ``nu x nv`` equal cells, each of weight 1/S;
* :func:`mesh_target`: a mesh's surface, sampled with probability proportional to area by
  ``trimesh.sample.sample_surface`` with a fixed seed, each sample of weight 1/S.

A study names what to see by a spec resolved in each design's scene (``Task(sight=...)``):
:class:`ScreenFace` (one face of a box obstacle, a display with a character height) or
:class:`Surface` (an obstacle's whole surface, primitives tessellated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike

from kinematics.errors import check_choice, check_finite_array, check_finite_number, fail, is_int
from kinematics.scene import Scene

# A sample this close to the first surface its ray meets counts as that surface [m]: cedo's
# choice, the 2 mm within which primitives are tessellated (kinematics.scene.Obstacle), so a
# sample on a tessellated cylinder is not hidden by the exact cylinder it approximates.
SAMPLE_TOLERANCE = 2e-3
FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


@dataclass(frozen=True, eq=False)
class SightTarget:
    """An object to see.

    name : str
    points : (S, 3) float, surface samples in the world [m]
    normals : (S, 3) float unit outward normals, or None (a point: no facing)
    weights : (S,) float > 0, summing to 1
    display : bool, a screen: its zone and viewing distance count (``ergo.visual_field``)
    character_height : float [m], the display's character height (displays only)
    """

    name: str
    points: np.ndarray
    normals: np.ndarray | None
    weights: np.ndarray
    display: bool = False
    character_height: float | None = None

    def __post_init__(self) -> None:
        P = check_finite_array(f"sight {self.name!r}.points", np.atleast_2d(self.points), (None, 3))
        if len(P) == 0:
            raise fail(f"sight {self.name!r}.points", "no samples", "an object needs at least one sample")
        w = check_finite_array(f"sight {self.name!r}.weights", self.weights, (len(P),))
        if np.any(w <= 0):
            raise fail(f"sight {self.name!r}.weights", w.tolist(), "every weight must be > 0")
        object.__setattr__(self, "points", P)
        object.__setattr__(self, "weights", w / w.sum())
        if self.normals is not None:
            N = check_finite_array(f"sight {self.name!r}.normals", np.atleast_2d(self.normals), (len(P), 3))
            norm = np.linalg.norm(N, axis=1)
            if np.any(norm < 1e-12):
                raise fail(f"sight {self.name!r}.normals", "a zero vector", "every normal needs a direction")
            object.__setattr__(self, "normals", N / norm[:, None])
        if self.display:
            object.__setattr__(self, "character_height", check_finite_number(
                f"sight {self.name!r}.character_height", self.character_height, low=0.0, low_open=True))

    @property
    def n_samples(self) -> int:
        return len(self.points)

    @property
    def centre(self) -> np.ndarray:
        """The weighted mean of the samples [m]: where the planner aims the eyes."""
        return self.weights @ self.points


def point_target(point: ArrayLike, name: str = "point") -> SightTarget:
    """A point to see: one sample, no normal (seen from every side)."""
    return SightTarget(name, check_finite_array(name, point, (3,))[None], None, np.ones(1))


def rectangle_target(centre: ArrayLike, normal: ArrayLike, width: float, height: float, *,
                     up: ArrayLike = (0.0, 0.0, 1.0), grid: tuple = (8, 5), name: str = "face",
                     display: bool = False, character_height: float | None = None) -> SightTarget:
    """A flat rectangle (a screen's face): ``grid`` = (across, up) cells, a sample at each centre.

    centre (3,) [m]; normal (3,) the side it is seen from; width along normal x up, height
    along up projected onto the face [m]; ``up`` must not be parallel to ``normal``.
    """
    c = check_finite_array(f"sight {name!r}.centre", centre, (3,))
    n = check_finite_array(f"sight {name!r}.normal", normal, (3,))
    if np.linalg.norm(n) < 1e-12:
        raise fail(f"sight {name!r}.normal", n.tolist(), "must be a non-zero vector")
    n = n / np.linalg.norm(n)
    w = check_finite_number(f"sight {name!r}.width", width, low=0.0, low_open=True)
    h = check_finite_number(f"sight {name!r}.height", height, low=0.0, low_open=True)
    u = check_finite_array(f"sight {name!r}.up", up, (3,))
    v = u - n * (u @ n)
    if np.linalg.norm(v) < 1e-9:
        raise fail(f"sight {name!r}.up", u.tolist(), "must not be parallel to the normal")
    v /= np.linalg.norm(v)
    across = np.cross(v, n)
    if not (len(grid) == 2 and all(is_int(g) and g >= 1 for g in grid)):
        raise fail(f"sight {name!r}.grid", grid, "expected (across, up), integers >= 1")
    a = (np.arange(grid[0]) + 0.5) / grid[0] - 0.5
    b = (np.arange(grid[1]) + 0.5) / grid[1] - 0.5
    A, B = np.meshgrid(a * w, b * h, indexing="ij")
    P = c + A.reshape(-1, 1) * across + B.reshape(-1, 1) * v
    return SightTarget(name, P, np.broadcast_to(n, P.shape).copy(), np.ones(len(P)), display=display,
                       character_height=character_height)


def mesh_target(mesh: trimesh.Trimesh, *, samples: int = 64, seed: int = 0, name: str = "mesh") -> SightTarget:
    """A mesh's surface: ``samples`` points drawn by area with ``seed`` (trimesh), equal weights."""
    if not isinstance(mesh, trimesh.Trimesh):
        raise fail(f"sight {name!r}.mesh", type(mesh).__name__, "expected a trimesh.Trimesh")
    if not (is_int(samples) and samples >= 1):
        raise fail(f"sight {name!r}.samples", samples, "expected an integer >= 1")
    if not np.isfinite(mesh.vertices).all():
        raise fail(f"sight {name!r}.mesh", "non-finite vertices", "every vertex must be finite")
    if not mesh.area > 1e-12:
        raise fail(f"sight {name!r}.mesh", f"area {mesh.area:g} m^2", "an object to see needs a surface (area > 0)")
    P, faces = trimesh.sample.sample_surface(mesh, int(samples), seed=int(seed))
    return SightTarget(name, np.asarray(P, float), np.asarray(mesh.face_normals[faces], float), np.ones(len(P)))


# --------------------------------------------------------------------------- specs a Task names
@dataclass(frozen=True)
class ScreenFace:
    """A display: the face of the box obstacle ``obstacle`` whose outward normal is the box's
    local ``face`` axis ("-x": the side facing -x in the box's own frame).

    grid : (across, up) samples; character_height : the text's character height [m], which
    sets the best viewing distances (``ergo.visual_field.distance_weight``)
    """

    obstacle: str
    face: str = "-x"
    character_height: float = 0.0035
    grid: tuple = (8, 5)

    def __post_init__(self) -> None:
        if not isinstance(self.obstacle, str) or not self.obstacle:
            raise fail("sight.obstacle", self.obstacle, "expected the name of a box obstacle")
        check_choice("sight.face", self.face, FACES)
        object.__setattr__(self, "character_height", check_finite_number(
            "sight.character_height", self.character_height, low=0.0, low_open=True))
        if not (isinstance(self.grid, (tuple, list)) and len(self.grid) == 2
                and all(is_int(g) and g >= 1 for g in self.grid)):
            raise fail("sight.grid", self.grid, "expected (across, up), integers >= 1")
        object.__setattr__(self, "grid", tuple(int(g) for g in self.grid))

    def build(self, scene: Scene) -> SightTarget:
        """The face's samples in this design's scene."""
        ob = scene.obstacle(self.obstacle)
        if ob.kind != "box":
            raise fail("sight.obstacle", self.obstacle, f"a ScreenFace needs a box obstacle, not a {ob.kind.value}")
        axis, sign = "xyz".index(self.face[1]), (1.0 if self.face[0] == "+" else -1.0)
        R, size = ob.pose[:3, :3], np.asarray(ob.geometry["size"], float)
        normal = sign * R[:, axis]
        centre = ob.pose[:3, 3] + normal * size[axis] / 2
        # The face's "up": the box axis among the other two nearest the world's vertical.
        others = [k for k in range(3) if k != axis]
        k_up = max(others, key=lambda k: abs(R[2, k]))
        k_across = others[0] if others[1] == k_up else others[1]
        up = R[:, k_up] * (1.0 if R[2, k_up] >= 0 else -1.0)
        return rectangle_target(centre, normal, size[k_across], size[k_up], up=up, grid=self.grid,
                                name=self.obstacle, display=True, character_height=self.character_height)


@dataclass(frozen=True)
class Surface:
    """An obstacle's whole surface (a part to see), ``samples`` drawn by area with ``seed``.

    A solid seen from one side shows at most about half its surface: a convex part's
    visibility is at most about 0.5, and its far side counts against every design alike.
    """

    obstacle: str
    samples: int = 64
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.obstacle, str) or not self.obstacle:
            raise fail("sight.obstacle", self.obstacle, "expected the name of an obstacle")
        for key in ("samples", "seed"):
            value = getattr(self, key)
            if not (is_int(value) and value >= (1 if key == "samples" else 0)):
                raise fail(f"sight.{key}", value, "expected an integer >= 1" if key == "samples"
                           else "expected an integer >= 0")

    def build(self, scene: Scene) -> SightTarget:
        """The obstacle's surface samples in this design's scene (the bits of :func:`mesh_target`
        of ``Obstacle.mesh()``, without building the Trimesh: see :func:`_area_samples`)."""
        ob = scene.obstacle(self.obstacle)
        V, F = ob.local_mesh_data()
        W = V @ ob.pose[:3, :3].T + ob.pose[:3, 3]              # as Obstacle.mesh() places them
        return _area_samples(W, np.asarray(F, np.int64), self.samples, self.seed, self.obstacle)


def _area_samples(V: np.ndarray, F: np.ndarray, samples: int, seed: int, name: str) -> SightTarget:
    """``mesh_target(trimesh.Trimesh(V, F, process=False), ...)`` of finite world vertices V,
    computed as trimesh computes it (``trimesh.sample.sample_surface``, ``Trimesh.area_faces``
    and ``face_normals``, operation for operation: the same bits, which the tests check) but
    without a Trimesh and its caches, a design's scene building one per task."""
    tri = V[F]
    edges = tri[:, 1:, :] - tri[:, :2, :]
    cross = np.cross(edges[:, 0], edges[:, 1])
    area = np.sqrt((cross**2).sum(axis=1)) / 2.0
    if not area.sum() > 1e-12:
        raise fail(f"sight {name!r}.mesh", f"area {area.sum():g} m^2", "an object to see needs a surface (area > 0)")
    weight_cum = np.cumsum(area)
    random = np.random.default_rng(int(seed)).random
    face = np.searchsorted(weight_cum, random(int(samples)) * weight_cum[-1])
    origins = V[F[:, 0]]
    vectors = V[F[:, 1:]] - origins[:, None, :]
    lengths = random((len(face), 2, 1))
    lengths[lengths.sum(axis=1).reshape(-1) > 1.0] -= 1.0
    P = (vectors[face] * np.abs(lengths)).sum(axis=1) + origins[face]
    norm = np.sqrt(np.dot(cross * cross, [1.0] * 3))        # trimesh.util.unitize
    valid = norm > trimesh.tol.zero
    norm[valid] **= -1
    unit = cross * norm.reshape((-1, 1))
    unit[~valid] = 0.0                                       # a degenerate face: no normal
    return SightTarget(name, P, unit[face], np.ones(len(P)))


SIGHT_SPECS = (ScreenFace, Surface)
