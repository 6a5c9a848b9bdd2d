"""Which obstacle parts a posture-prediction problem must keep the body clear of, and how.

A capsule (segment a-b, radius r) and a convex part are apart exactly when some plane separates
them: a unit normal n and an offset c with n.a + r <= c, n.b + r <= c and n.v - rho >= c for
every support point v of the part (its vertices; rho its rounding: a sphere's or a capsule's
radius). ``ergo.held_posture`` makes (n, c) variables of its problem for the nearest convex
parts, so the optimiser chooses the plane, and the answer does not depend on the posture the
pairs were found at (a plane fixed at one posture lets a forearm on a desk edge stop wherever it
touched). A mesh is not convex: the piece of it nearest the body is held apart as if it were
(:func:`near_pairs`), and the answer is checked by FCL.

Support points [m], world frame: a box's 8 corners; a prism piece's vertices; a cylinder's
circumscribed regular ``CYLINDER_SIDES``-gon prism (it contains the cylinder: a little
conservative, by at most r (1 / cos(pi / sides) - 1)); a sphere's centre, a capsule's two cap
centres, with their radius.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from kinematics.scene import ObstacleKind
from kinematics.scene.collision import CollisionChecker
from kinematics.scene.polygon import extrude

__all__ = ["CYLINDER_SIDES", "SUPPORT_POINTS", "Pairs", "near_pairs", "part_supports"]

SUPPORT_POINTS = 16      # support points per part in the problem (fewer are padded by repeats)
CYLINDER_SIDES = 8       # sides of the polygon a cylinder is held apart as (8: 8 % larger radius)
MESH_SPACING_M = 0.02    # a mesh's surface points at most this far apart on each triangle
MESH_GRID_MAX = 40       # but no finer than 40 steps along a triangle's longest edge


def _world(pose: np.ndarray, P: np.ndarray) -> np.ndarray:
    return P @ pose[:3, :3].T + pose[:3, 3]


def _obstacle_supports(o) -> list:
    """Per FCL part of obstacle o, (points (k, 3), rounding [m]) or None (a mesh: not convex)."""
    g, pose = o.geometry, np.asarray(o.pose)
    match o.kind:
        case ObstacleKind.BOX:
            h = np.asarray(g["size"], float) / 2
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
            return [(_world(pose, corners), 0.0)]
        case ObstacleKind.SPHERE:
            return [(pose[:3, 3][None].copy(), float(g["radius"]))]
        case ObstacleKind.CAPSULE:
            half = float(g["length"]) / 2
            return [(_world(pose, np.array([[0, 0, -half], [0, 0, half]], float)), float(g["radius"]))]
        case ObstacleKind.CYLINDER:
            k = CYLINDER_SIDES
            R = float(g["radius"]) / math.cos(math.pi / k)
            ring = np.array([[R * math.cos(2 * math.pi * i / k), R * math.sin(2 * math.pi * i / k)] for i in range(k)])
            half = float(g["height"]) / 2
            return [(_world(pose, extrude(ring, -half, half)), 0.0)]
        case ObstacleKind.PRISM:
            z0, z1 = float(g["z"][0]), float(g["z"][1])
            return [(_world(pose, extrude(np.asarray(g["polygon"])[ring], z0, z1)), 0.0) for ring in g["pieces"]]
    return [None]


def part_supports(checker: CollisionChecker) -> tuple:
    """Per FCL part of the checker (``checker.part_owner`` order), its support points and
    rounding, or None; kept by the scene for its set of obstacles."""
    key = ("ergo.separation.supports", tuple(id(o) for o in checker.obstacles))

    def build() -> tuple:
        out = []
        for o in checker.obstacles:
            for item in _obstacle_supports(o):
                if item is not None and len(item[0]) > SUPPORT_POINTS:
                    item = None                  # too many points for the problem: a fixed plane
                out.append(item)
        return tuple(out)
    got = checker.scene.derived(key, build)
    if len(got) != len(checker.part_owner):
        raise RuntimeError("support points do not match the checker's parts")  # pragma: no cover
    return got


@dataclass(frozen=True)
class Pairs:
    """The (shape, part) pairs near one posture, nearest first: ``items`` tuples of (shape,
    part, normal from the shape to the part (3,), a point between them (3,), the part's support
    points (k, 3), their rounding [m]); ``gaps`` their FCL distances [m] (0: in contact)."""

    items: tuple
    gaps: tuple = ()

    def within(self, gap: float) -> set:
        """The (shape, part) pairs closer than ``gap`` [m]."""
        return {(s, o) for (s, o, *_), d in zip(self.items, self.gaps, strict=True) if d < gap}

    @property
    def pairs(self) -> set:
        """Every (shape, part) pair."""
        return {(s, o) for s, o, *_ in self.items}


def _part_boxes(checker: CollisionChecker) -> np.ndarray:
    """(P, 2, 3) [m]: the world AABB of each of the checker's parts (``part_owner`` order)."""
    key = ("ergo.separation.boxes", tuple(id(o) for o in checker.obstacles))
    return checker.scene.derived(key, lambda: np.concatenate([o.part_aabbs() for o in checker.obstacles])
                                 if checker.obstacles else np.zeros((0, 2, 3)))


def _box_near(boxes: np.ndarray, lo: np.ndarray, hi: np.ndarray, within: float) -> np.ndarray:
    """Indices of the parts whose AABB is nearer than ``within`` to the box lo-hi: the AABBs'
    gap is a lower bound of the shapes' distance, so the others need no FCL query."""
    gap = np.maximum(0.0, np.maximum(boxes[:, 0] - hi, lo - boxes[:, 1]))
    return np.flatnonzero(np.sqrt((gap * gap).sum(axis=1)) < within)


def _segment_distances(V: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (k,) of points V (k, 3) from the segment a-b."""
    d = b - a
    t = np.clip((V - a) @ d / max(float(d @ d), 1e-18), 0.0, 1.0)
    return np.linalg.norm(V - (a + t[:, None] * d), axis=1)


def _mesh_points(o) -> np.ndarray:
    """Points covering a mesh obstacle's surface, in the world frame, kept by the obstacle: its
    vertices and, on each triangle, a barycentric grid at most MESH_SPACING_M apart (a long
    triangle's vertices are far from the body that touches its middle)."""
    def build() -> np.ndarray:
        mesh = o.mesh()                           # the obstacle's own world placement
        V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
        out = [V]
        for a, b, c in V[F]:
            edge = max(np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c))
            n = min(MESH_GRID_MAX, max(1, math.ceil(edge / MESH_SPACING_M)))
            if n > 1:
                i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
                keep = (i + j) <= n
                u, v = i[keep] / n, j[keep] / n
                out.append(a + u[:, None] * (b - a) + v[:, None] * (c - a))
        return np.unique(np.concatenate(out).round(9), axis=0)
    return o.derived(("ergo.separation.surface_points",), build)


def _supports_near(checker: CollisionChecker, supports: tuple, o: int, ends: np.ndarray) -> tuple:
    """Part o's support points and rounding as held apart from the segment ``ends`` (2, 3): a
    mesh's SUPPORT_POINTS surface points nearest the segment."""
    if supports[o] is not None:
        return supports[o]
    V_all = _mesh_points(checker.obstacles[checker.part_owner[o]])
    return V_all[np.argsort(_segment_distances(V_all, *ends), kind="stable")[:SUPPORT_POINTS]], 0.0


def _sorted_pairs(nearest: dict) -> Pairs:
    found = sorted(nearest.values(), key=lambda item: (item[0], item[1], item[2]))
    return Pairs(tuple(item[1:] for item in found), tuple(item[0] for item in found))


def _keep(nearest: dict, s: int, o: int, d: float, ends: np.ndarray, V: np.ndarray, rho: float) -> None:
    """Record pair (s, o) at distance d, its plane's guess from the segment ``ends`` to V."""
    centre = ends.mean(axis=0)
    gap = V.mean(axis=0) - centre
    n = gap / max(float(np.linalg.norm(gap)), 1e-12)
    nearest[s, o] = (d, s, o, n, (centre + V.mean(axis=0)) / 2, V, rho)


def near_pairs(checker: CollisionChecker, Ts: np.ndarray, shapes: tuple, within: float,
               targets: Sequence = ()) -> Pairs:
    """The pairs of ``shapes`` (body shape indices) and the checker's parts closer than ``within``
    [m] in any of the postures of frames Ts (K, n+1, 4, 4), colliding ones included, nearest
    first (each pair once, as it is in the posture where it is nearest).

    ``targets``: (point (3,), shapes) where shapes will be, e.g. the hand's at a reach target: each
    part closer than ``within`` to the point is paired with them too, at the point's distance
    (the parts round a target are then held apart before an answer first goes there).

    A mesh part's support points are its SUPPORT_POINTS surface points (:func:`_mesh_points`)
    nearest the shape's axis: the piece of it near the body, held apart as if it were convex (where the body sits in a
    hollow of the mesh, that problem has no solution, and the planner's end is kept)."""
    parts = checker.fcl_parts()
    supports = part_supports(checker)
    boxes = _part_boxes(checker)
    request = fcl.DistanceRequest()
    nearest: dict = {}
    for T in Ts:
        for s in shapes:
            a = checker.posed_shape(T, s)
            shape = checker.body.shapes[s]
            ends = _world(T[shape.frame], np.array([shape.p0, shape.p1]))
            for o in _box_near(boxes, ends.min(axis=0) - shape.radius, ends.max(axis=0) + shape.radius, within):
                part = parts[o]
                d = max(0.0, fcl.distance(a, part, request, fcl.DistanceResult()))
                if d >= within or ((s, o) in nearest and nearest[s, o][0] <= d):
                    continue
                _keep(nearest, s, o, d, ends, *_supports_near(checker, supports, o, ends))
    for point, near_shapes in targets:
        point = np.asarray(point, float)
        probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(point))
        ends = np.array([point, point])
        for o in _box_near(boxes, point, point, within):
            d = max(0.0, fcl.distance(probe, parts[o], request, fcl.DistanceResult()))
            if d >= within:
                continue
            V, rho = _supports_near(checker, supports, o, ends)
            for s in near_shapes:
                if (s, o) not in nearest or nearest[s, o][0] > d:
                    _keep(nearest, s, o, d, ends, V, rho)
    return _sorted_pairs(nearest)
