"""Visibility: can the eyes see a target, frame by frame along a trajectory (paper 2.3.1).

A target is visible when it lies inside the view cone about the line of sight and no obstacle
is hit closer than the target along the ray from the eyes to it. Rays are infinite: the first
hit distance is compared with the target distance, so an obstacle behind the target does not
hide it, and a target lying on an obstacle's surface (a screen's centre) is seen.

Rays meet primitives exactly (box slabs, sphere and cylinder quadrics, capsules) and meshes and
prisms triangle by triangle (Moller & Trumbore 1997), vectorised over rays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_array, check_finite_number, fail
from kinematics.model import ArticulatedModel
from kinematics.scene import Scene

# Default half-angle of the view cone: 35 deg, the largest eye rotation from the normal line of
# sight without turning the head (MIL-STD-1472, visual fields: optimum 15 deg, maximum 35 deg).
DEFAULT_HALF_ANGLE = math.radians(35.0)
# A target closer than this to the first hit still counts as seen (it lies on that surface).
SURFACE_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class VisibilityResult:
    """Visibility over F frames.

    visible, in_cone, occluded : (F,) bool
    angle : (F,) float, the target's angle off the line of sight [rad]
    target_distance, hit_distance : (F,) float [m]; hit_distance is inf when the ray hits nothing
    fraction : float, the share of frames where the target is visible
    """

    visible: np.ndarray
    in_cone: np.ndarray
    occluded: np.ndarray
    angle: np.ndarray
    target_distance: np.ndarray
    hit_distance: np.ndarray
    fraction: float

    @property
    def final_visible(self) -> bool:
        """Whether the target is seen in the last frame."""
        return bool(self.visible[-1])


# --------------------------------------------------------------------------- ray casting
def _slab(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Entry distance of rays into an axis-aligned box centred at 0 (inf if missed)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (-half - o) * inv, (half - o) * inv
    lo = np.nanmax(np.minimum(t1, t2), axis=1)
    hi = np.nanmin(np.maximum(t1, t2), axis=1)
    t = np.where(lo > 0, lo, hi)           # a ray starting inside exits at hi
    return np.where((hi >= lo) & (hi > 0), t, np.inf)


def _sphere(o: np.ndarray, d: np.ndarray, r: float) -> np.ndarray:
    b = (o * d).sum(1)
    c = (o * o).sum(1) - r * r
    disc = b * b - c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t = np.where(-b - sq > 0, -b - sq, -b + sq)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def _cylinder_side(o, d, r, half):
    """Hits of rays on the side of a z-axis cylinder |z| <= half (both roots)."""
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    disc = b * b - a * c
    ok = (disc >= 0) & (a > 1e-15)
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([(-b - sq) / a, (-b + sq) / a], axis=1)
    z = o[:, 2:3] + roots * d[:, 2:3]
    good = ok[:, None] & (roots > 0) & (np.abs(z) <= half)
    return np.where(good, roots, np.inf).min(axis=1)


def _cylinder(o, d, r, height):
    half = height / 2
    t = _cylinder_side(o, d, r, half)
    with np.errstate(divide="ignore", invalid="ignore"):
        for zc in (-half, half):
            tc = (zc - o[:, 2]) / d[:, 2]
            p = o[:, :2] + tc[:, None] * d[:, :2]
            cap = (tc > 0) & ((p ** 2).sum(1) <= r * r)
            t = np.where(cap, np.minimum(t, tc), t)
    return t


def _capsule(o, d, r, length):
    half = length / 2
    t = _cylinder_side(o, d, r, half)
    for zc in (-half, half):
        t = np.minimum(t, _sphere(o - [0.0, 0.0, zc], d, r))
    return t


def _triangles(o, d, V, F) -> np.ndarray:
    """First hit of each ray on a triangle mesh (Moller-Trumbore)."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return _moller_trumbore(np.ascontiguousarray(o, dtype=float), np.ascontiguousarray(d, dtype=float),
                            np.ascontiguousarray(A), np.ascontiguousarray(B - A), np.ascontiguousarray(C - A))


@numba.njit(cache=True, nogil=True)
def _moller_trumbore(o, d, A, e1, e2):  # pragma: no cover - compiled
    """Smallest t > 0 of each ray o + t d on the triangles (A, A + e1, A + e2); inf on none."""
    out = np.full(o.shape[0], np.inf)
    for i in range(o.shape[0]):
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        for f in range(A.shape[0]):
            # p = d x e2, det = e1 . p
            px = dy * e2[f, 2] - dz * e2[f, 1]
            py = dz * e2[f, 0] - dx * e2[f, 2]
            pz = dx * e2[f, 1] - dy * e2[f, 0]
            det = e1[f, 0] * px + e1[f, 1] * py + e1[f, 2] * pz
            if not abs(det) > 1e-14:
                continue
            inv = 1.0 / det
            sx, sy, sz = o[i, 0] - A[f, 0], o[i, 1] - A[f, 1], o[i, 2] - A[f, 2]
            u = (sx * px + sy * py + sz * pz) * inv
            if u < 0.0:
                continue
            # q = s x e1
            qx = sy * e1[f, 2] - sz * e1[f, 1]
            qy = sz * e1[f, 0] - sx * e1[f, 2]
            qz = sx * e1[f, 1] - sy * e1[f, 0]
            v = (qx * dx + qy * dy + qz * dz) * inv
            t = (qx * e2[f, 0] + qy * e2[f, 1] + qz * e2[f, 2]) * inv
            if v >= 0.0 and u + v <= 1.0 and t > 0.0 and t < out[i]:
                out[i] = t
    return out


def ray_hits(scene: Scene, origins: ArrayLike, directions: ArrayLike) -> np.ndarray:
    """Distance to the first obstacle along each ray.

    Parameters
    ----------
    scene : Scene
    origins : (N, 3) float [m]
    directions : (N, 3) float, need not be unit

    Returns
    -------
    t : (N,) float, distance along the unit direction [m]; inf where nothing is hit
    """
    o = check_finite_array("origins", origins, (None, 3))
    d = check_finite_array("directions", directions, (None, 3))
    if len(o) != len(d):
        raise fail("directions", f"{len(d)} rays", f"expected one per origin ({len(o)})")
    norm = np.linalg.norm(d, axis=1)
    if np.any(norm < 1e-12):
        raise fail("directions", "a zero vector", "every ray needs a direction")
    d = d / norm[:, None]
    best = np.full(len(o), np.inf)
    for ob in scene.obstacles:
        R, p = ob.pose[:3, :3], ob.pose[:3, 3]
        lo, ld = (o - p) @ R, d @ R                      # rays in the obstacle's frame
        g = ob.geometry
        if ob.kind == "box":
            t = _slab(lo, ld, np.asarray(g["size"]) / 2)
        elif ob.kind == "sphere":
            t = _sphere(lo, ld, g["radius"])
        elif ob.kind == "cylinder":
            t = _cylinder(lo, ld, g["radius"], g["height"])
        elif ob.kind == "capsule":
            t = _capsule(lo, ld, g["radius"], g["length"])
        else:
            # The AABB first: most rays miss most meshes.
            near = np.isfinite(_aabb_hit(o, d, ob.aabb))
            t = np.full(len(o), np.inf)
            if near.any():
                V, F = ob.local_mesh_data()
                t[near] = _triangles(lo[near], ld[near], V, F)
        best = np.minimum(best, t)
    return best


def _aabb_hit(o, d, aabb) -> np.ndarray:
    centre, half = (aabb[0] + aabb[1]) / 2, (aabb[1] - aabb[0]) / 2 + 1e-9
    return _slab(o - centre, d, half)


# --------------------------------------------------------------------------- visibility
def visibility(eyes: ArrayLike, sight: ArrayLike, target: ArrayLike, scene: Scene | None, *,
               half_angle: float = DEFAULT_HALF_ANGLE) -> VisibilityResult:
    """Whether a target is seen from eye positions along lines of sight.

    Parameters
    ----------
    eyes : (F, 3) float, eye positions [m]
    sight : (F, 3) float, line-of-sight directions
    target : (3,) or (F, 3) float, one target, or one per frame [m]
    scene : Scene or None (no obstacles)
    half_angle : float, half-angle of the view cone [rad], in (0, pi]
    """
    eyes = check_finite_array("eyes", np.atleast_2d(eyes), (None, 3))
    sight = check_finite_array("sight", np.atleast_2d(sight), (None, 3))
    target = check_finite_array("target", target)
    if target.shape not in ((3,), (len(eyes), 3)):
        raise fail("target", f"array of shape {target.shape}", f"expected (3,) or ({len(eyes)}, 3)")
    if len(sight) != len(eyes):
        raise fail("sight", f"{len(sight)} directions", f"expected one per eye position ({len(eyes)})")
    half_angle = check_finite_number("half_angle", half_angle, low=0.0, high=math.pi, low_open=True)
    to = target - eyes
    dist = np.linalg.norm(to, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = (to * sight).sum(1) / (dist * np.linalg.norm(sight, axis=1))
    angle = np.where(dist > 1e-12, np.arccos(np.clip(cos, -1.0, 1.0)), 0.0)
    in_cone = angle <= half_angle
    if scene is None or not scene.obstacles:
        hit = np.full(len(eyes), np.inf)
    else:
        safe = np.where(dist[:, None] > 1e-12, to, sight)
        hit = ray_hits(scene, eyes, safe)
    occluded = hit < dist - SURFACE_TOLERANCE
    visible = in_cone & ~occluded
    return VisibilityResult(visible=visible, in_cone=in_cone, occluded=occluded, angle=angle,
                            target_distance=dist, hit_distance=hit, fraction=float(visible.mean()))


def model_visibility(model: ArticulatedModel, Q: ArrayLike, target: ArrayLike, scene: Scene | None, *,
                     effector: str = "eyes", half_angle: float = DEFAULT_HALF_ANGLE) -> VisibilityResult:
    """Visibility of a target from a model's eye effector along postures Q (F, n)."""
    e = model.effector(effector)
    if e.direction is None:
        raise fail("effector", effector, "needs an effector with a line of sight (e.g. 'eyes')")
    T = model.fk(Q)
    return visibility(e.position(T), e.world_direction(T), target, scene, half_angle=half_angle)


def fixed_eye_visibility(eye: ArrayLike, points: ArrayLike, scene: Scene | None, *, look_at: ArrayLike | None = None,
                         half_angle: float = DEFAULT_HALF_ANGLE) -> VisibilityResult:
    """Visibility of moving points from a fixed eye (the paper's RRR: an observer at a fixed
    point watching the robot's tip).

    Parameters
    ----------
    eye : (3,) float, the fixed eye [m]
    points : (F, 3) float, the point watched in each frame [m]
    scene : Scene or None
    look_at : (3,) float, where the observer looks; defaults to the mean of the points
    half_angle : half-angle of the view cone [rad]
    """
    eye = check_finite_array("eye", eye, (3,))
    P = check_finite_array("points", np.atleast_2d(points), (None, 3))
    aim = P.mean(axis=0) if look_at is None else check_finite_array("look_at", look_at, (3,))
    if np.linalg.norm(aim - eye) < 1e-12:
        raise fail("look_at", aim.tolist(), "must differ from the eye position")
    return visibility(np.broadcast_to(eye, P.shape), np.broadcast_to(aim - eye, P.shape), P, scene,
                      half_angle=half_angle)
