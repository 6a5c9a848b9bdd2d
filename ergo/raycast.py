"""Rays against a scene: the distance to the first obstacle along each ray.

:func:`ray_hits` casts every ray against every obstacle of the scene in one compiled pass
(:func:`scene_hits`): the visibility of a case asks it for thousands of rays (frames x
surface samples), and a pass per obstacle in numpy spent more time in Python than in
arithmetic. :func:`reference_ray_hits` is the same computation obstacle by obstacle in numpy,
kept as the plain form the tests compare the compiled pass with.

Rays are infinite (a hit distance, compared by the caller with how far it looks). They meet
primitives exactly (box slabs, sphere and cylinder quadrics, capsules) and meshes and prisms
triangle by triangle (Moller & Trumbore 1997), a mesh's triangles in spatial chunks
(``kinematics.scene.derived.mesh_world_chunks``) behind its bounding box.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_array, fail
from kinematics.scene import Scene
from kinematics.scene.derived import mesh_world_chunks

# The obstacle kinds of the compiled pass (scene_hits).
_BOX, _SPHERE, _CYLINDER, _CAPSULE, _MESH = 0, 1, 2, 3, 4


def slab_entry(o: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Entry distance of rays into an axis-aligned box centred at 0 (inf if missed)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (-half - o) * inv, (half - o) * inv
    lo = np.nanmax(np.minimum(t1, t2), axis=1)
    hi = np.nanmin(np.maximum(t1, t2), axis=1)
    t = np.where(lo > 0, lo, hi)           # a ray starting inside exits at hi
    return np.where((hi >= lo) & (hi > 0), t, np.inf)


@numba.njit(cache=True, nogil=True)
def _box_hit(ox, oy, oz, dx, dy, dz, R, p, hx, hy, hz):  # pragma: no cover - compiled
    """The slab test of one world ray o + t d against a box posed (R, p), half sides h: the ray
    in the box's frame axis by axis; the entry distance, the exit for a ray starting inside,
    inf on a miss."""
    lx, ly, lz = _box_origin(ox, oy, oz, R, p)
    return _box_slab(lx, ly, lz, dx, dy, dz, R, hx, hy, hz)


@numba.njit(cache=True, nogil=True)
def _box_origin(ox, oy, oz, R, p):  # pragma: no cover - compiled
    """The ray's origin in the frame of a box posed (R, p), axis by axis."""
    return ((ox - p[0]) * R[0, 0] + (oy - p[1]) * R[1, 0] + (oz - p[2]) * R[2, 0],
            (ox - p[0]) * R[0, 1] + (oy - p[1]) * R[1, 1] + (oz - p[2]) * R[2, 1],
            (ox - p[0]) * R[0, 2] + (oy - p[1]) * R[1, 2] + (oz - p[2]) * R[2, 2])


@numba.njit(cache=True, nogil=True)
def _box_slab(lx, ly, lz, dx, dy, dz, R, hx, hy, hz):  # pragma: no cover - compiled
    """:func:`_box_hit` from the ray's origin l in the box's frame (``_box_origin``; once per
    run of rays from one eye) and its world direction d."""
    half = (hx, hy, hz)
    loc = (lx, ly, lz)
    lo, hi = -np.inf, np.inf
    for k in range(3):
        ok = loc[k]
        dk = dx * R[0, k] + dy * R[1, k] + dz * R[2, k]
        if dk == 0.0:
            if ok < -half[k] or ok > half[k]:
                lo, hi = np.inf, -np.inf
            continue
        t1, t2 = (-half[k] - ok) / dk, (half[k] - ok) / dk
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    if hi >= lo and hi > 0.0:
        return lo if lo > 0.0 else hi
    return np.inf


@numba.njit(cache=True, nogil=True)
def _box_hits(o, d, R, p, half):  # pragma: no cover - compiled
    """The slab test of :func:`slab_entry` for world rays o + t d against one box posed (R, p)
    (:func:`_box_hit` ray by ray): the entry distance, the exit for a ray starting inside, inf on
    a miss."""
    out = np.full(o.shape[0], np.inf)
    for i in range(o.shape[0]):
        out[i] = _box_hit(o[i, 0], o[i, 1], o[i, 2], d[i, 0], d[i, 1], d[i, 2], R, p, half[0], half[1], half[2])
    return out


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


@numba.njit(cache=True, nogil=True)
def _chunked_hit(ox, oy, oz, dx, dy, dz, limit, tri, chunks, c0, c1):  # pragma: no cover - compiled
    """Smallest t > 0 of the world ray o + t d on the triangles of chunks[c0:c1] (their first
    triangle an index into ``tri`` (F, 3, 3)), chunk by chunk
    (``kinematics.scene.derived.mesh_world_chunks``): a chunk whose box the ray enters beyond
    its best hit so far, or beyond ``limit``, is skipped. Moller & Trumbore (1997); inf on none."""
    o = (ox, oy, oz)
    d = (dx, dy, dz)
    best = np.inf
    for c in range(c0, c1):
        lo, hi = 0.0, min(best, limit)
        for k in range(3):
            dk = d[k]
            if dk == 0.0:
                if o[k] < chunks[c, k] - 1e-9 or o[k] > chunks[c, 3 + k] + 1e-9:
                    lo, hi = 1.0, 0.0
                continue
            t1, t2 = (chunks[c, k] - 1e-9 - o[k]) / dk, (chunks[c, 3 + k] + 1e-9 - o[k]) / dk
            lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
        if lo > hi:
            continue
        first, count = int(chunks[c, 6]), int(chunks[c, 7])
        for f in range(first, first + count):
            ax, ay, az = tri[f, 0, 0], tri[f, 0, 1], tri[f, 0, 2]
            e1x, e1y, e1z = tri[f, 1, 0] - ax, tri[f, 1, 1] - ay, tri[f, 1, 2] - az
            e2x, e2y, e2z = tri[f, 2, 0] - ax, tri[f, 2, 1] - ay, tri[f, 2, 2] - az
            px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
            det = e1x * px + e1y * py + e1z * pz
            if not abs(det) > 1e-14:
                continue
            inv = 1.0 / det
            sx, sy, sz = ox - ax, oy - ay, oz - az
            u = (sx * px + sy * py + sz * pz) * inv
            if u < 0.0:
                continue
            qx, qy, qz = sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x
            v = (qx * dx + qy * dy + qz * dz) * inv
            t = (qx * e2x + qy * e2y + qz * e2z) * inv
            if v >= 0.0 and u + v <= 1.0 and t > 0.0 and t < best:
                best = t
    return best


@numba.njit(cache=True, nogil=True)
def _chunked_hits(o, d, limit, tri, chunks):  # pragma: no cover - compiled
    """:func:`_chunked_hit` of each ray (R, 3) on one mesh's triangles and chunks, (R,)."""
    out = np.full(o.shape[0], np.inf)
    for i in range(o.shape[0]):
        out[i] = _chunked_hit(o[i, 0], o[i, 1], o[i, 2], d[i, 0], d[i, 1], d[i, 2], limit[i], tri, chunks,
                              0, chunks.shape[0])
    return out


def reference_ray_hits(scene: Scene, origins: ArrayLike, directions: ArrayLike, *,
                       max_distance: ArrayLike | None = None, any_below: bool = False) -> np.ndarray:
    """:func:`ray_hits` obstacle by obstacle in numpy, its plain form (the tests hold the
    compiled pass to it): the same parameters and the same distances (with ``any_below``, the
    nearest hit, which is one below ``max_distance`` whenever any is)."""
    o, d, limit = _rays(origins, directions, max_distance)
    best = np.full(len(o), np.inf)
    for ob in scene.obstacles:
        R, p = ob.pose[:3, :3], ob.pose[:3, 3]
        g = ob.geometry
        if ob.kind == "box":
            best = np.minimum(best, _box_hits(o, d, np.ascontiguousarray(R), np.ascontiguousarray(p),
                                              np.asarray(g["size"], float) / 2))
            continue
        if ob.kind in ("sphere", "cylinder", "capsule"):
            lo, ld = (o - p) @ R, d @ R                  # rays in the obstacle's frame
        if ob.kind == "sphere":
            t = _sphere(lo, ld, g["radius"])
        elif ob.kind == "cylinder":
            t = _cylinder(lo, ld, g["radius"], g["height"])
        elif ob.kind == "capsule":
            t = _capsule(lo, ld, g["radius"], g["length"])
        else:
            # The AABB first: most rays miss most meshes, or meet them beyond what they look at;
            # then chunk by chunk.
            near = _aabb_hit(o, d, ob.aabb) < limit
            t = np.full(len(o), np.inf)
            if near.any():
                tri, chunks = mesh_world_chunks(ob)
                lim = np.broadcast_to(limit, len(o))[near]
                t[near] = _chunked_hits(np.ascontiguousarray(o[near]), np.ascontiguousarray(d[near]),
                                        np.ascontiguousarray(lim, dtype=float), tri, chunks)
        best = np.minimum(best, t)
    return best


def _aabb_hit(o, d, aabb) -> np.ndarray:
    """Where the rays enter a mesh's bounding box: 0 for a ray that starts inside it (its
    triangles may lie anywhere ahead), inf on a miss."""
    centre, half = (aabb[0] + aabb[1]) / 2, (aabb[1] - aabb[0]) / 2 + 1e-9
    return np.where(_inside(o - centre, half), 0.0, slab_entry(o - centre, d, half))


def _inside(o: np.ndarray, half: np.ndarray) -> np.ndarray:
    return np.all(np.abs(o) <= half, axis=1)


@numba.njit(cache=True, nogil=True)
def _sphere_hit(ox, oy, oz, dx, dy, dz, r):  # pragma: no cover - compiled
    """:func:`_sphere` of one ray in the sphere's frame."""
    b = ox * dx + oy * dy + oz * dz
    c = (ox * ox + oy * oy + oz * oz) - r * r
    disc = b * b - c
    sq = math.sqrt(max(disc, 0.0))
    t = -b - sq if -b - sq > 0 else -b + sq
    return t if disc >= 0 and t > 0 else np.inf


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _side_hit(ox, oy, oz, dx, dy, dz, r, half):  # pragma: no cover - compiled
    """:func:`_cylinder_side` of one ray in the cylinder's frame (both roots)."""
    a = dx * dx + dy * dy
    b = ox * dx + oy * dy
    c = (ox * ox + oy * oy) - r * r
    disc = b * b - a * c
    if not (disc >= 0 and a > 1e-15):
        return np.inf
    sq = math.sqrt(max(disc, 0.0))
    best = np.inf
    for root in ((-b - sq) / a, (-b + sq) / a):
        if root > 0 and abs(oz + root * dz) <= half and root < best:
            best = root
    return best


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cylinder_hit(ox, oy, oz, dx, dy, dz, r, height):  # pragma: no cover - compiled
    """:func:`_cylinder` of one ray in the cylinder's frame: the side, then each cap."""
    half = height / 2
    t = _side_hit(ox, oy, oz, dx, dy, dz, r, half)
    for zc in (-half, half):
        tc = (zc - oz) / dz
        px, py = ox + tc * dx, oy + tc * dy
        if tc > 0 and px * px + py * py <= r * r:
            t = min(t, tc)
    return t


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _capsule_hit(ox, oy, oz, dx, dy, dz, r, length):  # pragma: no cover - compiled
    """:func:`_capsule` of one ray in the capsule's frame: the side, then each end's sphere."""
    half = length / 2
    t = _side_hit(ox, oy, oz, dx, dy, dz, r, half)
    for zc in (-half, half):
        t = min(t, _sphere_hit(ox - 0.0, oy - 0.0, oz - zc, dx, dy, dz, r))
    return t


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _aabb_entry(ox, oy, oz, dx, dy, dz, centre, half):  # pragma: no cover - compiled
    """:func:`_aabb_hit` of one ray: ``slab_entry`` with its NaN rules (a NaN bound, 0 x inf on
    an axis the ray runs along a face of, is left out of the max and min as nanmax and nanmin
    leave it; all three NaN: no hit)."""
    o = (ox - centre[0], oy - centre[1], oz - centre[2])
    d = (dx, dy, dz)
    lo, hi = np.nan, np.nan
    for k in range(3):
        inv = 1.0 / d[k]
        t1, t2 = (-half[k] - o[k]) * inv, (half[k] - o[k]) * inv
        if np.isnan(t1) or np.isnan(t2):
            continue
        a, b = min(t1, t2), max(t1, t2)
        lo = a if np.isnan(lo) else max(lo, a)
        hi = b if np.isnan(hi) else min(hi, b)
    if abs(o[0]) <= half[0] and abs(o[1]) <= half[1] and abs(o[2]) <= half[2]:
        return 0.0                       # starts inside: the mesh's triangles may lie anywhere ahead
    return lo if hi >= lo and hi > 0 else np.inf


# The margin [rad] by which a bounding sphere must clear a run's cone of rays to be left out of
# it: far above the rounding of any hit test, so no ray that could meet the shape is lost.
CONE_MARGIN = 1e-6


@numba.njit(cache=True, nogil=True)
def run_cone(o: np.ndarray, d: np.ndarray, key: np.ndarray, start: int) -> tuple:  # pragma: no cover - compiled
    """The run of rays from ``start`` that share its origin and its ``key`` (R,) (a frame): its
    end, the unit axis of its directions and the cone's half-angle about it [rad] (pi when the
    directions cancel: no cone)."""
    ox, oy, oz, k = o[start, 0], o[start, 1], o[start, 2], key[start]
    end = start
    sx = sy = sz = 0.0
    while end < o.shape[0] and key[end] == k and o[end, 0] == ox and o[end, 1] == oy and o[end, 2] == oz:
        n = math.sqrt(d[end, 0] ** 2 + d[end, 1] ** 2 + d[end, 2] ** 2)
        sx, sy, sz = sx + d[end, 0] / n, sy + d[end, 1] / n, sz + d[end, 2] / n
        end += 1
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    if s < 1e-9:
        return end, 0.0, 0.0, 1.0, math.pi
    sx, sy, sz = sx / s, sy / s, sz / s
    cos_min = 1.0
    for i in range(start, end):
        n = math.sqrt(d[i, 0] ** 2 + d[i, 1] ** 2 + d[i, 2] ** 2)
        cos_min = min(cos_min, (d[i, 0] * sx + d[i, 1] * sy + d[i, 2] * sz) / n)
    return end, sx, sy, sz, math.acos(max(min(cos_min, 1.0), -1.0))


@numba.njit(cache=True, nogil=True)
def outside_cone(ox: float, oy: float, oz: float, ax: float, ay: float, az: float, half: float,
                 cx: float, cy: float, cz: float, radius: float) -> bool:  # pragma: no cover - compiled
    """Whether the sphere (centre c, radius) lies outside the cone from o about the unit axis a
    with half-angle ``half`` by more than CONE_MARGIN: no ray of the cone can meet it. A sphere
    holding the apex is never outside."""
    mx, my, mz = cx - ox, cy - oy, cz - oz
    L = math.sqrt(mx * mx + my * my + mz * mz)
    if L <= radius or half >= math.pi:
        return False
    off = math.acos(max(min((mx * ax + my * ay + mz * az) / L, 1.0), -1.0))
    return off > half + math.asin(radius / L) + CONE_MARGIN


@numba.njit(cache=True, nogil=True)
def _sphere_out(ox, oy, oz, dx, dy, dz, bound, limit):  # pragma: no cover - compiled
    """Whether the ray o + t d (d unit) can meet nothing inside the sphere ``bound`` (centre,
    radius) at 0 < t < limit: its line passes the sphere, or the sphere lies behind the origin or
    beyond the limit (an occlusion query: a hit there would not count). The radius carries the
    bounding spheres' 1e-9 padding, far above the rounding of these products."""
    vx, vy, vz = bound[0] - ox, bound[1] - oy, bound[2] - oz
    b = vx * dx + vy * dy + vz * dz
    r = bound[3]
    return vx * vx + vy * vy + vz * vz - b * b > r * r or b + r < 0.0 or b - r >= limit


@numba.njit(cache=True, nogil=True, error_model="numpy")
def scene_hits(o: np.ndarray, d: np.ndarray, limit: np.ndarray, stop_below: bool, kind: np.ndarray,
               R: np.ndarray, p: np.ndarray, g: np.ndarray, tri: np.ndarray, chunks: np.ndarray,
               bound: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """The first hit of each ray (R, 3), d unit, on K obstacles, (R,) [m], inf on none.

    kind (K,) int: _BOX, _SPHERE, _CYLINDER, _CAPSULE or _MESH; R (K, 3, 3), p (K, 3) each
    obstacle's world pose; g (K, 6): a box's half sides, a sphere's radius, a cylinder's radius
    and height, a capsule's radius and length, a mesh's AABB centre (3) and half sides padded by
    1e-9 (3); ``tri`` (F, 3, 3) and ``chunks`` (C, 12) every mesh's triangles and chunks, a
    mesh's chunks from p[k, 0] to p[k, 1]; limit (R,): a mesh whose box the ray enters beyond
    it is skipped; bound (K, 4): each obstacle's bounding sphere (centre, radius): a run of rays
    from one origin (one eye to an object's samples) leaves out the obstacles outside its cone.
    stop_below: a ray's obstacles are left at its first hit below its limit, and an obstacle
    whose bounding sphere it passes, or meets only behind it or beyond its limit, is not tested
    (the caller reads only whether it meets something before its limit; the first hit found
    below it is returned, not the nearest). The ray's origin in each box's, cylinder's,
    sphere's and capsule's frame is computed once per run (one eye's rays): the same products.
    """
    K = kind.shape[0]
    out = np.full(o.shape[0], np.inf)
    culled = np.zeros(K, dtype=np.bool_)
    same = np.zeros(o.shape[0], dtype=np.int64)
    local = np.zeros((K, 3))                             # the run's origin in each obstacle's frame
    run_end = 0
    for i in range(o.shape[0]):
        ox, oy, oz, dx, dy, dz = o[i, 0], o[i, 1], o[i, 2], d[i, 0], d[i, 1], d[i, 2]
        if i == run_end:
            run_end, ax, ay, az, half = run_cone(o, d, same, i)
            for k in range(K):
                culled[k] = outside_cone(ox, oy, oz, ax, ay, az, half, bound[k, 0], bound[k, 1], bound[k, 2],
                                         bound[k, 3])
                if kind[k] == _BOX:                      # the same products as each ray's own
                    local[k, 0], local[k, 1], local[k, 2] = _box_origin(ox, oy, oz, R[k], p[k])
                elif kind[k] != _MESH:
                    qx, qy, qz = ox - p[k, 0], oy - p[k, 1], oz - p[k, 2]
                    local[k, 0] = qx * R[k, 0, 0] + qy * R[k, 1, 0] + qz * R[k, 2, 0]
                    local[k, 1] = qx * R[k, 0, 1] + qy * R[k, 1, 1] + qz * R[k, 2, 1]
                    local[k, 2] = qx * R[k, 0, 2] + qy * R[k, 1, 2] + qz * R[k, 2, 2]
        best = np.inf
        for k in range(K):
            if culled[k] or (stop_below and _sphere_out(ox, oy, oz, dx, dy, dz, bound[k], limit[i])):
                continue
            if kind[k] == _BOX:
                t = _box_slab(local[k, 0], local[k, 1], local[k, 2], dx, dy, dz, R[k], g[k, 0], g[k, 1], g[k, 2])
            elif kind[k] == _MESH:
                if not _aabb_entry(ox, oy, oz, dx, dy, dz, g[k, :3], g[k, 3:]) < limit[i]:
                    continue
                t = _chunked_hit(ox, oy, oz, dx, dy, dz, limit[i], tri, chunks, int(p[k, 0]), int(p[k, 1]))
            else:                                        # the ray in the obstacle's frame
                lx, ly, lz = local[k, 0], local[k, 1], local[k, 2]
                ex = dx * R[k, 0, 0] + dy * R[k, 1, 0] + dz * R[k, 2, 0]
                ey = dx * R[k, 0, 1] + dy * R[k, 1, 1] + dz * R[k, 2, 1]
                ez = dx * R[k, 0, 2] + dy * R[k, 1, 2] + dz * R[k, 2, 2]
                if kind[k] == _SPHERE:
                    t = _sphere_hit(lx, ly, lz, ex, ey, ez, g[k, 0])
                elif kind[k] == _CYLINDER:
                    t = _cylinder_hit(lx, ly, lz, ex, ey, ez, g[k, 0], g[k, 1])
                else:
                    t = _capsule_hit(lx, ly, lz, ex, ey, ez, g[k, 0], g[k, 1])
            best = min(best, t)
            if stop_below and best < limit[i]:
                break
        out[i] = best
    return out


def scene_pack(scene: Scene) -> tuple:
    """The scene's obstacles as :func:`scene_hits` reads them (meshes and prisms as triangles),
    packed once per scene: kept while the scene holds the same obstacles (a design's cases all
    look into one scene; an obstacle added later makes a new pack)."""
    obstacles = scene.obstacles
    # A scene only ever gains obstacles (names are unique, none is removed): their count names them.
    return scene.derived(("ergo.raycast.scene_pack", len(obstacles)), lambda: _packed(obstacles))


def _packed(obstacles: tuple) -> tuple:
    K = len(obstacles)
    kind = np.zeros(K, dtype=np.int64)
    R, p, g = np.zeros((K, 3, 3)), np.zeros((K, 3)), np.zeros((K, 6))
    tris, chunks, n_tri, n_chunk = [], [], 0, 0
    for k, ob in enumerate(obstacles):
        geo = ob.geometry
        R[k], p[k] = ob.pose[:3, :3], ob.pose[:3, 3]
        if ob.kind == "box":
            kind[k], g[k, :3] = _BOX, np.asarray(geo["size"], float) / 2
        elif ob.kind == "sphere":
            kind[k], g[k, 0] = _SPHERE, geo["radius"]
        elif ob.kind == "cylinder":
            kind[k], g[k, :2] = _CYLINDER, (geo["radius"], geo["height"])
        elif ob.kind == "capsule":
            kind[k], g[k, :2] = _CAPSULE, (geo["radius"], geo["length"])
        else:
            tri, ch = mesh_world_chunks(ob)
            ch = ch.copy()
            ch[:, 6] += n_tri                            # its first triangle among all the meshes'
            kind[k] = _MESH
            p[k, :2] = n_chunk, n_chunk + len(ch)
            g[k, :3], g[k, 3:] = (ob.aabb[0] + ob.aabb[1]) / 2, (ob.aabb[1] - ob.aabb[0]) / 2 + 1e-9
            tris.append(tri)
            chunks.append(ch)
            n_tri, n_chunk = n_tri + len(tri), n_chunk + len(ch)
    tri = np.ascontiguousarray(np.concatenate(tris)) if tris else np.zeros((0, 3, 3))
    ch = np.ascontiguousarray(np.concatenate(chunks)) if chunks else np.zeros((0, 12))
    # Each obstacle's bounding sphere: its box's centre and half-diagonal, padded like the boxes.
    box = np.array([ob.aabb for ob in obstacles]).reshape(K, 2, 3)
    bound = np.zeros((K, 4))
    bound[:, :3] = box.mean(axis=1)
    bound[:, 3] = np.linalg.norm(box[:, 1] - box[:, 0], axis=1) / 2 + 1e-9
    return kind, R, p, g, tri, ch, bound


def ray_hits(scene: Scene, origins: ArrayLike, directions: ArrayLike, *,
             max_distance: ArrayLike | None = None, any_below: bool = False) -> np.ndarray:
    """Distance to the first obstacle along each ray, every obstacle in one compiled pass.

    Parameters
    ----------
    scene : Scene
    origins : (N, 3) float [m]
    directions : (N, 3) float, need not be unit
    max_distance : (N,) float or None: only hits closer than this matter (an occluder must lie
        before the target), so a mesh or prism whose bounding box the ray enters beyond it is
        skipped and reported as no hit
    any_below : the caller reads only whether each ray meets something closer than
        ``max_distance`` (an occlusion test): a ray's obstacles are left at its first hit below
        it, and that hit is returned rather than the nearest (the same verdict, at less cost;
        about a third of a maintenance case's rays are hidden, most by a box met before a mesh)

    Returns
    -------
    t : (N,) float, distance along the unit direction [m]; inf where nothing is hit
    """
    o, d, limit = _rays(origins, directions, max_distance)
    if not scene.obstacles:
        return np.full(len(o), np.inf)
    return scene_hits(o, d, np.ascontiguousarray(np.broadcast_to(limit, len(o)), dtype=float),
                       bool(any_below) and max_distance is not None, *scene_pack(scene))


def _rays(origins: ArrayLike, directions: ArrayLike, max_distance: ArrayLike | None) -> tuple:
    """Validated origins (N, 3), unit directions (N, 3) and the limit (N,) or inf."""
    o = np.ascontiguousarray(check_finite_array("origins", origins, (None, 3)), dtype=float)
    d = check_finite_array("directions", directions, (None, 3))
    if len(o) != len(d):
        raise fail("directions", f"{len(d)} rays", f"expected one per origin ({len(o)})")
    norm = np.linalg.norm(d, axis=1)
    if np.any(norm < 1e-12):
        raise fail("directions", "a zero vector", "every ray needs a direction")
    d = np.ascontiguousarray(d / norm[:, None])
    limit = np.inf if max_distance is None else check_finite_array("max_distance", max_distance, (len(o),))
    return o, d, limit
