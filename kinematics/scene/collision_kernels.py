"""The compiled (numba) screening of a posture's pairs before FCL, and the data layout it reads.

:func:`screen` decides, per posture, which (body shape, obstacle part) and (shape, shape) pairs
FCL must still look at:

1. bounding boxes: the world AABBs of the body shapes (capsule end points +- radius, box centre
   +- |R| half extents) against the obstacle parts' static world AABBs and, for self-collision,
   against each other. A pair whose boxes are apart by more than ``reach`` is free.
2. exact primitive distances: a body capsule against an obstacle sphere, capsule, box or
   cylinder, and capsule against capsule for self-collision, are measured (closed-form segment
   distances; for boxes and cylinders a golden-section search, Kiefer 1953, of the convex
   signed distance). A distance above ``free_above`` is free, one below ``hit_below`` a proven
   collision.
3. the same thresholds for convex prism pieces against capsules and boxes, by separating axes
   (a lower bound of the distance; minus the penetration depth when they overlap), and for
   meshes against capsules, by the distance to the nearest triangle (a mesh is a surface for
   FCL, so a capsule inside a closed mesh without touching it is free).

Everything else goes to FCL. :class:`kinematics.scene.CollisionChecker` chooses the thresholds
so that every pair decided here is one FCL decides the same way.

numba reads module globals as compile-time constants, so the codes below are free in the kernel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from kinematics.model import Box, Capsule
from kinematics.scene.polygon import extrude
from kinematics.scene.scene import Obstacle, ObstacleKind

# Body shape types (column 1 of shape_i).
SHAPE_CAPSULE, SHAPE_BOX = 0, 1
# Obstacle parts the kernel can measure exactly; PART_FCL parts always go to FCL. A convex
# prism piece (PART_PRISM) is bounded by separating axes (see _prism_gap); a mesh (PART_MESH,
# a surface for FCL) is measured triangle by triangle against capsules.
PART_FCL, PART_SPHERE, PART_CAPSULE, PART_BOX, PART_CYLINDER, PART_PRISM, PART_MESH = 0, 1, 2, 3, 4, 5, 6
# Kernel verdicts other than "n pairs for FCL".
NON_FINITE, PROVEN_HIT = -1, -2
# Golden-section search for the distance of a segment to a box or cylinder: the bracket
# shrinks by (sqrt(5) - 1) / 2 per step, to 0.618**60 ~ 3e-13 of the segment,
# far below the checker's prefilter band (cedo's choice of iteration count).
GOLDEN_SECTION = 0.6180339887498949
GOLDEN_ITERATIONS = 60
_NO_MASK = np.zeros(0, dtype=np.bool_)   # screen's: every pair
# Length of part_parameters' vector (a box's centre, row-major rotation and half extents).
PART_PARAMETERS = 15
# Triangles per chunk of a mesh: the screening skips a chunk whose box is far (cedo's choice).
MESH_CHUNK = 16


class SceneArrays(NamedTuple):
    """What the screening kernels read of one checker: its body shapes, the scene's obstacle
    parts, its thresholds and its scratch buffers (see :func:`screen` for each field), built
    once by the checker (``CollisionChecker.screen_arrays``)."""

    shape_f: np.ndarray
    shape_i: np.ndarray
    local: np.ndarray
    parts: np.ndarray
    part_kind: np.ndarray
    part_f: np.ndarray
    prism_v: np.ndarray
    mesh_t: np.ndarray
    mesh_c: np.ndarray
    spairs: np.ndarray
    free_above: float
    hit_below: float
    reach: float
    exact: bool
    out: np.ndarray
    R_out: np.ndarray
    t_out: np.ndarray


@numba.njit(cache=True, nogil=True, inline="always")
def _point_segment(px, py, pz, ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    """Distance from point p to segment a-b [m]."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    wx, wy, wz = px - ax, py - ay, pz - az
    dd = dx * dx + dy * dy + dz * dz
    t = 0.0
    if dd > 0.0:
        t = min(max((wx * dx + wy * dy + wz * dz) / dd, 0.0), 1.0)
    ex, ey, ez = wx - t * dx, wy - t * dy, wz - t * dz
    return math.sqrt(ex * ex + ey * ey + ez * ez)


@numba.njit(cache=True, nogil=True)
def _segment_segment(p, q, a, b):  # pragma: no cover - compiled
    """Distance between segments p-q and a-b [m].

    The minimum lies at an end point of one segment (four point-segment distances) or at the
    interior critical point; each candidate is the distance of two actual points on the
    segments, so rounding can only overestimate, and near-parallel segments (where the
    interior solve is ill-conditioned) have their minimum within |L| * 1e-6 of an end case.
    """
    best = _point_segment(p[0], p[1], p[2], a[0], a[1], a[2], b[0], b[1], b[2])
    best = min(best, _point_segment(q[0], q[1], q[2], a[0], a[1], a[2], b[0], b[1], b[2]))
    best = min(best, _point_segment(a[0], a[1], a[2], p[0], p[1], p[2], q[0], q[1], q[2]))
    best = min(best, _point_segment(b[0], b[1], b[2], p[0], p[1], p[2], q[0], q[1], q[2]))
    d1x, d1y, d1z = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    d2x, d2y, d2z = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    rx, ry, rz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    A = d1x * d1x + d1y * d1y + d1z * d1z
    E = d2x * d2x + d2y * d2y + d2z * d2z
    B = d1x * d2x + d1y * d2y + d1z * d2z
    C = d1x * rx + d1y * ry + d1z * rz
    F = d2x * rx + d2y * ry + d2z * rz
    den = A * E - B * B
    if den > 1e-12 * A * E and A > 0.0 and E > 0.0:
        s = (B * F - C * E) / den
        t = (A * F - B * C) / den
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            ex = rx + s * d1x - t * d2x
            ey = ry + s * d1y - t * d2y
            ez = rz + s * d1z - t * d2z
            best = min(best, math.sqrt(ex * ex + ey * ey + ez * ez))
    return best


@numba.njit(cache=True, nogil=True, inline="always")
def _sd_box(x, y, z, g):  # pragma: no cover - compiled
    """Signed distance from a point to a box g = [c(3), R row-major (9), h(3)] [m]."""
    wx, wy, wz = x - g[0], y - g[1], z - g[2]
    qx = abs(g[3] * wx + g[6] * wy + g[9] * wz) - g[12]
    qy = abs(g[4] * wx + g[7] * wy + g[10] * wz) - g[13]
    qz = abs(g[5] * wx + g[8] * wy + g[11] * wz) - g[14]
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return math.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)


@numba.njit(cache=True, nogil=True, inline="always")
def _sd_cylinder(x, y, z, g):  # pragma: no cover - compiled
    """Signed distance from a point to a solid cylinder g = [c(3), unit axis(3), r, half height] [m]."""
    wx, wy, wz = x - g[0], y - g[1], z - g[2]
    h = wx * g[3] + wy * g[4] + wz * g[5]
    px, py, pz = wx - h * g[3], wy - h * g[4], wz - h * g[5]
    qr = math.sqrt(px * px + py * py + pz * pz) - g[6]
    qh = abs(h) - g[7]
    ox, oh = max(qr, 0.0), max(qh, 0.0)
    return math.sqrt(ox * ox + oh * oh) + min(max(qr, qh), 0.0)


@numba.njit(cache=True, nogil=True)
def _segment_convex(p, q, g, kind, r, hit_below, free_above):  # pragma: no cover - compiled
    """Smallest signed distance from the points of segment p-q to a box or cylinder [m], or the
    first value v found with v - r < hit_below (a capsule of radius r proven to hit), or a
    value v with v - r > free_above once every point is proven that far (proven apart).

    The signed distance to a convex set is convex, so along the segment it is unimodal and a
    golden-section search finds its minimum; the value returned is that of an actual point.
    The least value seen never rises from one iteration to the next and the search returns
    it, so once v - r < hit_below the answer's is too (rounding keeps the order): the search
    ends there, as the screening only compares the distance with its thresholds.

    Proven apart: the minimum lies in the bracket [lo, hi] (unimodal), and a signed distance
    moves at most as fast as the point, so no point of the bracket is nearer than
    max(fc, fd) - L (hi - lo), L the segment's length. Once that bound (less 1e-12 m for
    rounding) is above free_above + r, the full search's answer, the value of a point, is too.
    """
    dx, dy, dz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    apart = free_above + r + 1e-12
    lo, hi = 0.0, 1.0
    phi = GOLDEN_SECTION
    c = hi - phi * (hi - lo)
    d = lo + phi * (hi - lo)
    if kind == PART_BOX:
        fc = _sd_box(p[0] + c * dx, p[1] + c * dy, p[2] + c * dz, g)
        fd = _sd_box(p[0] + d * dx, p[1] + d * dy, p[2] + d * dz, g)
        best = min(_sd_box(p[0], p[1], p[2], g), _sd_box(q[0], q[1], q[2], g))
    else:
        fc = _sd_cylinder(p[0] + c * dx, p[1] + c * dy, p[2] + c * dz, g)
        fd = _sd_cylinder(p[0] + d * dx, p[1] + d * dy, p[2] + d * dz, g)
        best = min(_sd_cylinder(p[0], p[1], p[2], g), _sd_cylinder(q[0], q[1], q[2], g))
    for _ in range(GOLDEN_ITERATIONS):
        if min(best, min(fc, fd)) - r < hit_below or max(fc, fd) - length * (hi - lo) > apart:
            break
        if fc < fd:
            hi, d, fd = d, c, fc
            c = hi - phi * (hi - lo)
            if kind == PART_BOX:
                fc = _sd_box(p[0] + c * dx, p[1] + c * dy, p[2] + c * dz, g)
            else:
                fc = _sd_cylinder(p[0] + c * dx, p[1] + c * dy, p[2] + c * dz, g)
        else:
            lo, c, fc = c, d, fd
            d = lo + phi * (hi - lo)
            if kind == PART_BOX:
                fd = _sd_box(p[0] + d * dx, p[1] + d * dy, p[2] + d * dz, g)
            else:
                fd = _sd_cylinder(p[0] + d * dx, p[1] + d * dy, p[2] + d * dz, g)
    return min(best, min(fc, fd))


@numba.njit(cache=True, nogil=True)
def _capsule_part(p, q, r, kind, g, hit_below, free_above):  # pragma: no cover - compiled
    """Distance of a capsule (segment p-q, radius r) to a sphere, capsule, box or cylinder [m],
    or for a box or cylinder any value below ``hit_below`` once one is found (a proven hit), or
    above ``free_above`` once every point is proven that far (proven apart).

    Negative when they overlap (then not the penetration depth, but negative exactly when
    some point of the segment lies within r of the part's inside).
    """
    if kind == PART_SPHERE:
        return _point_segment(g[0], g[1], g[2], p[0], p[1], p[2], q[0], q[1], q[2]) - r - g[3]
    if kind == PART_CAPSULE:
        return _segment_segment(p, q, g[0:3], g[3:6]) - r - g[6]
    return _segment_convex(p, q, g, kind, r, hit_below, free_above) - r


@numba.njit(cache=True, nogil=True)
def _point_triangle_plane(p, a, b, c):  # pragma: no cover - compiled
    """Distance from p to triangle abc when p projects inside it, else inf [m]."""
    e1x, e1y, e1z = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    e2x, e2y, e2z = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    wx, wy, wz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d11 = e1x * e1x + e1y * e1y + e1z * e1z
    d12 = e1x * e2x + e1y * e2y + e1z * e2z
    d22 = e2x * e2x + e2y * e2y + e2z * e2z
    w1 = wx * e1x + wy * e1y + wz * e1z
    w2 = wx * e2x + wy * e2y + wz * e2z
    den = d11 * d22 - d12 * d12
    if not den > 1e-30:
        return math.inf                     # degenerate: its edges decide
    u = (d22 * w1 - d12 * w2) / den
    v = (d11 * w2 - d12 * w1) / den
    if u < 0.0 or v < 0.0 or u + v > 1.0:
        return math.inf
    ex, ey, ez = wx - u * e1x - v * e2x, wy - u * e1y - v * e2y, wz - u * e1z - v * e2z
    return math.sqrt(ex * ex + ey * ey + ez * ez)


@numba.njit(cache=True, nogil=True)
def _segment_crosses_triangle(p, q, a, b, c):  # pragma: no cover - compiled
    """Whether segment p-q passes through the inside of triangle abc (Moller-Trumbore)."""
    dx, dy, dz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    e1x, e1y, e1z = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    e2x, e2y, e2z = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    hx, hy, hz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
    det = e1x * hx + e1y * hy + e1z * hz
    if abs(det) < 1e-30:
        return False                        # parallel: the edges and end points decide
    sx, sy, sz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    u = (sx * hx + sy * hy + sz * hz) / det
    if u < 0.0 or u > 1.0:
        return False
    qx, qy, qz = sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x
    v = (dx * qx + dy * qy + dz * qz) / det
    if v < 0.0 or u + v > 1.0:
        return False
    t = (e2x * qx + e2y * qy + e2z * qz) / det
    return 0.0 <= t <= 1.0


@numba.njit(cache=True, nogil=True)
def _segment_mesh(p, q, lo, hi, tri, chunks, first, count, r, free_above, hit_below):  # pragma: no cover
    """Distance from segment p-q to the nearest triangle of chunks[first:first + count] [m], as far
    as the screening needs it: ``d = value - r`` is classed (d > free_above free, d < hit_below
    a hit, else FCL) as the exact nearest distance would be.

    Skipped, since they cannot change that class: triangles whose box lies more than
    ``free_above`` from the box lo-hi (the segment's, grown by r), or whose bounding sphere does
    (with 1e-9 m to spare for rounding), chunk by chunk first; the rest are measured, and the
    first one that proves a hit ends the pass. A measured triangle's distance is 0 when the
    segment crosses it, else the least of the segment's distances to its three edges and of its
    end points' distances to its inside. inf when every triangle is skipped.
    """
    best = math.inf
    for c in range(first, first + count):
        far = False
        for i in range(3):
            if chunks[c, i] - hi[i] > free_above or lo[i] - chunks[c, 3 + i] > free_above:
                far = True
                break
        if far or (_point_segment(chunks[c, 8], chunks[c, 9], chunks[c, 10], p[0], p[1], p[2], q[0], q[1], q[2])
                   - chunks[c, 11] - r > free_above + 1e-9):
            continue
        for f in range(int(chunks[c, 6]), int(chunks[c, 6]) + int(chunks[c, 7])):
            far = False
            for i in range(3):
                tlo = min(tri[f, 0, i], min(tri[f, 1, i], tri[f, 2, i]))
                thi = max(tri[f, 0, i], max(tri[f, 1, i], tri[f, 2, i]))
                if tlo - hi[i] > free_above or lo[i] - thi > free_above:
                    far = True
                    break
            if far:
                continue
            a, b, c3 = tri[f, 0], tri[f, 1], tri[f, 2]
            mx, my, mz = (a[0] + b[0] + c3[0]) / 3, (a[1] + b[1] + c3[1]) / 3, (a[2] + b[2] + c3[2]) / 3
            rad = math.sqrt(max((a[0] - mx) ** 2 + (a[1] - my) ** 2 + (a[2] - mz) ** 2,
                                max((b[0] - mx) ** 2 + (b[1] - my) ** 2 + (b[2] - mz) ** 2,
                                    (c3[0] - mx) ** 2 + (c3[1] - my) ** 2 + (c3[2] - mz) ** 2)))
            if _point_segment(mx, my, mz, p[0], p[1], p[2], q[0], q[1], q[2]) - rad - r > free_above + 1e-9:
                continue
            if _segment_crosses_triangle(p, q, a, b, c3):
                return 0.0
            d = min(_segment_segment(p, q, a, b), min(_segment_segment(p, q, b, c3), _segment_segment(p, q, c3, a)))
            d = min(d, min(_point_triangle_plane(p, a, b, c3), _point_triangle_plane(q, a, b, c3)))
            if d - r < hit_below:
                return d
            best = min(best, d)
    return best


@numba.njit(cache=True, nogil=True)
def _axis_gap(ax, ay, az, V, start, m, P0, P1, box, c, F, h):  # pragma: no cover - compiled
    """Gap between the projections of a prism piece and of a body shape on axis a, over |a|
    (negative: they overlap by that much), or -inf for a degenerate axis. The shape is the
    segment P0-P1 (a capsule's core) or, with ``box``, the box of centre c, axes the columns of
    F[:3, :3] and half extents h."""
    L = math.sqrt(ax * ax + ay * ay + az * az)
    if L < 1e-12:
        return -math.inf
    lo, hi = math.inf, -math.inf
    for v in range(start, start + 2 * m):
        t = ax * V[v, 0] + ay * V[v, 1] + az * V[v, 2]
        lo, hi = min(lo, t), max(hi, t)
    if box:
        mid = ax * c[0] + ay * c[1] + az * c[2]
        r = 0.0
        for i in range(3):
            r += h[i] * abs(ax * F[0, i] + ay * F[1, i] + az * F[2, i])
        slo, shi = mid - r, mid + r
    else:
        a = ax * P0[0] + ay * P0[1] + az * P0[2]
        b = ax * P1[0] + ay * P1[1] + az * P1[2]
        slo, shi = min(a, b), max(a, b)
    return max(lo - shi, slo - hi) / L


@numba.njit(cache=True, nogil=True)
def _prism_gap(V, start, m, P0, P1, box, c, F, h):  # pragma: no cover - compiled
    """Largest separating-axis gap between a convex prism piece (its 2m world vertices from
    V[start], the bottom ring then the top) and a box or a segment [m].

    The axes are the piece's face normals, the box's axes and the cross products of the
    shape's edge directions (box axes, or the segment) with the piece's edges. A positive gap
    is a lower bound of the distance; for a box the set is complete (Gottschalk et al. 1996),
    so a negative value is minus the penetration depth; for a segment a value <= 0 means the
    segment meets the piece.
    """
    zx, zy, zz = V[start + m, 0] - V[start, 0], V[start + m, 1] - V[start, 1], V[start + m, 2] - V[start, 2]
    best = _axis_gap(zx, zy, zz, V, start, m, P0, P1, box, c, F, h)
    n_dir = 3 if box else 1
    for i in range(m):
        j = start + (i + 1) % m
        ex, ey, ez = V[j, 0] - V[start + i, 0], V[j, 1] - V[start + i, 1], V[j, 2] - V[start + i, 2]
        best = max(best, _axis_gap(ey * zz - ez * zy, ez * zx - ex * zz, ex * zy - ey * zx,
                                   V, start, m, P0, P1, box, c, F, h))       # side normal e x z
    for k in range(n_dir):
        if box:
            dx, dy, dz = F[0, k], F[1, k], F[2, k]
            best = max(best, _axis_gap(dx, dy, dz, V, start, m, P0, P1, box, c, F, h))
        else:
            dx, dy, dz = P1[0] - P0[0], P1[1] - P0[1], P1[2] - P0[2]
        best = max(best, _axis_gap(dy * zz - dz * zy, dz * zx - dx * zz, dx * zy - dy * zx,
                                   V, start, m, P0, P1, box, c, F, h))
        for i in range(m):
            j = start + (i + 1) % m
            ex, ey, ez = V[j, 0] - V[start + i, 0], V[j, 1] - V[start + i, 1], V[j, 2] - V[start + i, 2]
            best = max(best, _axis_gap(dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex,
                                       V, start, m, P0, P1, box, c, F, h))
    return best


@numba.njit(cache=True, nogil=True, inline="always")
def _screen(T, k, moved, masked, sc):  # pragma: no cover - compiled
    """:func:`screen`; ``masked``: only the pairs with a shape that ``moved`` (see
    :func:`screen_moved`)."""
    shape_f, shape_i, local, parts, part_kind = sc.shape_f, sc.shape_i, sc.local, sc.parts, sc.part_kind
    part_f, prism_v, mesh_t, mesh_c, spairs = sc.part_f, sc.prism_v, sc.mesh_t, sc.mesh_c, sc.spairs
    free_above, hit_below, reach, exact = sc.free_above, sc.hit_below, sc.reach, sc.exact
    out, R_out, t_out = sc.out, sc.R_out, sc.t_out
    S = shape_f.shape[0]
    M = parts.shape[0]
    lo = np.empty((S, 3))
    hi = np.empty((S, 3))
    P0 = np.empty((S, 3))
    P1 = np.empty((S, 3))
    cen = np.empty(3)
    for s in range(S):
        F = T[k, shape_i[s, 0]]
        if shape_i[s, 1] == SHAPE_CAPSULE:
            r = shape_f[s, 6]
            for i in range(3):
                a = F[i, 0] * shape_f[s, 0] + F[i, 1] * shape_f[s, 1] + F[i, 2] * shape_f[s, 2] + F[i, 3]
                b = F[i, 0] * shape_f[s, 3] + F[i, 1] * shape_f[s, 4] + F[i, 2] * shape_f[s, 5] + F[i, 3]
                P0[s, i] = a
                P1[s, i] = b
                lo[s, i] = min(a, b) - r
                hi[s, i] = max(a, b) + r
        else:
            for i in range(3):
                c = F[i, 0] * shape_f[s, 0] + F[i, 1] * shape_f[s, 1] + F[i, 2] * shape_f[s, 2] + F[i, 3]
                e = abs(F[i, 0]) * shape_f[s, 3] + abs(F[i, 1]) * shape_f[s, 4] + abs(F[i, 2]) * shape_f[s, 5]
                lo[s, i] = c - e
                hi[s, i] = c + e
        for i in range(3):
            if not (math.isfinite(lo[s, i]) and math.isfinite(hi[s, i])):
                return NON_FINITE
    n = 0
    for s in range(S):
        if masked and not moved[s]:
            continue                      # as in the posture it moved from: free there
        for o in range(M):
            if (lo[s, 0] - reach <= parts[o, 1, 0] and parts[o, 0, 0] <= hi[s, 0] + reach
                    and lo[s, 1] - reach <= parts[o, 1, 1] and parts[o, 0, 1] <= hi[s, 1] + reach
                    and lo[s, 2] - reach <= parts[o, 1, 2] and parts[o, 0, 2] <= hi[s, 2] + reach):
                if exact and part_kind[o] == PART_PRISM:
                    capsule = shape_i[s, 1] == SHAPE_CAPSULE
                    F = T[k, shape_i[s, 0]]
                    for i in range(3):
                        cen[i] = (F[i, 0] * shape_f[s, 0] + F[i, 1] * shape_f[s, 1] + F[i, 2] * shape_f[s, 2]
                                  + F[i, 3])
                    g = _prism_gap(prism_v, int(part_f[o, 0]), int(part_f[o, 1]), P0[s], P1[s], not capsule,
                                   cen, F, shape_f[s, 3:6])
                    d = g - shape_f[s, 6] if capsule else g
                    if d > free_above:
                        continue
                    if g <= 0.0 and d < hit_below:
                        return PROVEN_HIT
                elif exact and shape_i[s, 1] == SHAPE_CAPSULE and part_kind[o] == PART_MESH:
                    # A surface: the capsule collides when its core comes within r of a triangle.
                    d = _segment_mesh(P0[s], P1[s], lo[s], hi[s], mesh_t, mesh_c, int(part_f[o, 0]),
                                      int(part_f[o, 1]), shape_f[s, 6], free_above, hit_below) - shape_f[s, 6]
                    if d > free_above:
                        continue
                    if d < hit_below:
                        return PROVEN_HIT
                elif exact and shape_i[s, 1] == SHAPE_CAPSULE and part_kind[o] != PART_FCL:
                    d = _capsule_part(P0[s], P1[s], shape_f[s, 6], part_kind[o], part_f[o], hit_below,
                                      free_above)
                    if d > free_above:
                        continue
                    if d < hit_below:
                        return PROVEN_HIT
                out[n, 0] = s
                out[n, 1] = o
                n += 1
    for p in range(spairs.shape[0]):
        i = spairs[p, 0]
        j = spairs[p, 1]
        if masked and not (moved[i] or moved[j]):
            continue
        if (lo[i, 0] - reach <= hi[j, 0] and lo[j, 0] <= hi[i, 0] + reach
                and lo[i, 1] - reach <= hi[j, 1] and lo[j, 1] <= hi[i, 1] + reach
                and lo[i, 2] - reach <= hi[j, 2] and lo[j, 2] <= hi[i, 2] + reach):
            if exact and shape_i[i, 1] == SHAPE_CAPSULE and shape_i[j, 1] == SHAPE_CAPSULE:
                d = _segment_segment(P0[i], P1[i], P0[j], P1[j]) - shape_f[i, 6] - shape_f[j, 6]
                if d > free_above:
                    continue
                if d < hit_below:
                    return PROVEN_HIT
            out[n, 0] = i
            out[n, 1] = M + j
            n += 1
    if n > 0:
        # World poses of the FCL geometries: frame @ local, written out.
        for s in range(S):
            F = T[k, shape_i[s, 0]]
            for i in range(3):
                for j in range(3):
                    R_out[s, i, j] = F[i, 0] * local[s, 0, j] + F[i, 1] * local[s, 1, j] + F[i, 2] * local[s, 2, j]
                t_out[s, i] = (F[i, 0] * local[s, 0, 3] + F[i, 1] * local[s, 1, 3] + F[i, 2] * local[s, 2, 3]
                               + F[i, 3])
    return n





@numba.njit(cache=True, nogil=True)
def screen(T: np.ndarray, k: int, sc: SceneArrays) -> int:  # pragma: no cover - compiled
    """Screen posture k: the pairs left for FCL, or a proven verdict.

    A pair whose AABBs are apart by more than ``reach`` is free. With ``exact``, a capsule
    against a sphere, capsule, box or cylinder (obstacle or body capsule) is measured: distance
    d > free_above is free, d < hit_below a collision; only the band in between, and every
    other pair, goes to FCL.

    Parameters
    ----------
    T : (N, F, 4, 4) float, world frames; only posture k is read
    k : int, the posture
    sc : SceneArrays, the checker's shapes, parts, thresholds and buffers:
    shape_f, shape_i : (S, 7) float, (S, 2) int, the body shapes (see :func:`pack_shapes`)
    local : (S, 4, 4) float, pose of each shape's FCL geometry in its frame
    parts : (M, 2, 3) float, world AABBs of the obstacle parts [m]
    part_kind : (M,) int, PART_* codes; part_f : (M, PART_PARAMETERS) float, their exact
        geometry when measurable (see :func:`part_parameters`; a prism piece: the index of its
        first vertex in prism_v and its ring size)
    prism_v : (V, 3) float, world vertices of the prism pieces (see :func:`prism_pieces`)
    mesh_t : (F, 3, 3) float, world triangles of the meshes, in chunks (see :func:`mesh_chunks`)
    mesh_c : (C, 12) float, the chunks: box lo (3), hi (3), first triangle, count, bounding sphere
        centre (3) and radius (a mesh part: the index of its first chunk and its count in part_f)
    spairs : (P, 2) int, self-collision pairs of shape indices
    free_above, hit_below, reach : float, the thresholds above [m]
    exact : bool, measure the measurable pairs (else bounding boxes only)
    out : (S * M + P, 2) int, written: (shape, other) rows for FCL, other < M an obstacle part,
        M + j body shape j
    R_out, t_out : (S, 3, 3), (S, 3) float, written when a row is: world rotation and
        translation of every shape's FCL geometry (frame @ local)

    Returns
    -------
    int : the number of rows (0: free), PROVEN_HIT, or NON_FINITE if a frame a shape uses is
    not finite.
    """
    return _screen(T, k, _NO_MASK, False, sc)


@numba.njit(cache=True, nogil=True)
def screen_moved(T: np.ndarray, k: int, moved: np.ndarray, sc: SceneArrays) -> int:  # pragma: no cover - compiled
    """:func:`screen` of a posture that moved only the shapes ``moved`` (S,) bool from a
    collision-free posture (a step of one joint): the pairs of two shapes that did not move, and
    of a shape that did not move with an obstacle, are bitwise as they were, so free, and are
    skipped. The verdict is the same collision or not (a proven hit, or FCL on fewer rows, all
    the skipped ones free); only the number of rows left to FCL can be smaller."""
    return _screen(T, k, moved, True, sc)


@numba.njit(cache=True, nogil=True)
def screen_many(T: np.ndarray, ks: np.ndarray, sc: SceneArrays, verdict: np.ndarray,
                stop: bool) -> int:  # pragma: no cover - compiled
    """:func:`screen` of the postures ``ks[0], ks[1], ...`` in one compiled loop.

    ``verdict[i]`` gets posture ks[i]'s answer (rows for FCL, 0 free, PROVEN_HIT or NON_FINITE).
    The loop ends after a NON_FINITE posture and, with ``stop``, after the first posture that is
    free or needs FCL (then ``out``, ``R_out``, ``t_out`` hold its rows and poses). Returns how
    many postures were screened.
    """
    for i in range(ks.shape[0]):
        n = screen(T, ks[i], sc)
        verdict[i] = n
        if n == NON_FINITE or (stop and n >= 0):
            return i + 1
    return ks.shape[0]


@numba.njit(cache=True, nogil=True)
def screen_many_moved(T: np.ndarray, ks: np.ndarray, moved: np.ndarray, sc: SceneArrays,
                      verdict: np.ndarray) -> int:  # pragma: no cover - compiled
    """:func:`screen_many` (without ``stop``) by :func:`screen_moved`: postures that moved only
    the shapes ``moved`` (S,) bool from one collision-free posture (the frames of the other
    shapes bitwise that posture's), each screened only for the pairs with a shape that moved."""
    for i in range(ks.shape[0]):
        n = screen_moved(T, ks[i], moved, sc)
        verdict[i] = n
        if n == NON_FINITE:
            return i + 1
    return ks.shape[0]


def part_parameters(obstacle: Obstacle) -> tuple[int, np.ndarray]:
    """Kernel code and parameters (PART_PARAMETERS,) of an obstacle, in its world pose [m].

    sphere [centre(3), radius]; capsule [end(3), end(3), radius]; box [centre(3), rotation
    row-major(9), half extents(3)]; cylinder [centre(3), unit axis(3), radius, half height];
    unused entries 0. Prisms and meshes give (PART_FCL, zeros).
    """
    g, pose = obstacle.geometry, obstacle.pose
    R, c = pose[:3, :3], pose[:3, 3]
    out = np.zeros(PART_PARAMETERS)
    match obstacle.kind:
        case ObstacleKind.SPHERE:
            out[:4] = [*c, g["radius"]]
            return PART_SPHERE, out
        case ObstacleKind.CAPSULE:
            half = R[:, 2] * g["length"] / 2
            out[:7] = [*(c - half), *(c + half), g["radius"]]
            return PART_CAPSULE, out
        case ObstacleKind.BOX:
            out[:] = [*c, *R.ravel(), *(np.asarray(g["size"]) / 2)]
            return PART_BOX, out
        case ObstacleKind.CYLINDER:
            out[:8] = [*c, *R[:, 2], g["radius"], g["height"] / 2]
            return PART_CYLINDER, out
    return PART_FCL, out


def prism_pieces(obstacle: Obstacle) -> list[np.ndarray]:
    """World vertices (2m, 3) of each convex piece of a prism, the bottom ring then the top, as
    FCL's convex pieces have them [m]."""
    g, pose = obstacle.geometry, obstacle.pose
    out = []
    for ring in g["pieces"]:
        V = extrude(np.asarray(g["polygon"])[ring], float(g["z"][0]), float(g["z"][1]))
        out.append(V @ pose[:3, :3].T + pose[:3, 3])
    return out


def mesh_triangles(obstacle: Obstacle) -> np.ndarray:
    """World triangles (F, 3, 3) of a mesh obstacle [m]."""
    V, F = obstacle.local_mesh_data()
    W = np.asarray(V, float) @ obstacle.pose[:3, :3].T + obstacle.pose[:3, 3]
    return np.ascontiguousarray(W[np.asarray(F, np.int64)])


@numba.njit(cache=True, nogil=True)
def _chunk_order(cen: np.ndarray, leaf: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mesh_chunks`' halving of the centroids (F, 3): the triangle order and each leaf's
    (start, count). Depth first, the lower half first; each part sorted stably along its
    widest axis (the first of equal ones), so the order is that of ``np.argsort(kind="stable")``."""
    F = len(cen)
    order = np.empty(F, dtype=np.int64)
    leaves = np.empty((max(1, 2 * F // leaf + 2), 2), dtype=np.int64)
    stack = [np.arange(F)]
    n_order, n_leaves = 0, 0
    while len(stack):
        idx = stack.pop()
        if len(idx) <= leaf:
            leaves[n_leaves, 0], leaves[n_leaves, 1] = n_order, len(idx)
            n_leaves += 1
            order[n_order:n_order + len(idx)] = idx
            n_order += len(idx)
            continue
        axis, widest = 0, -1.0
        for a in range(3):
            lo, hi = cen[idx[0], a], cen[idx[0], a]
            for i in idx:
                lo, hi = min(lo, cen[i, a]), max(hi, cen[i, a])
            if hi - lo > widest:
                axis, widest = a, hi - lo
        idx = idx[np.argsort(cen[idx, axis], kind="mergesort")]
        half = len(idx) // 2
        stack.append(idx[half:])
        stack.append(idx[:half])
    return order, leaves[:n_leaves]


@numba.njit(cache=True, nogil=True)
def _chunk_boxes(out: np.ndarray, leaves: np.ndarray, first: float) -> np.ndarray:
    """The (C, 12) rows of :func:`mesh_chunks` for its ordered triangles and leaves (start,
    count): box, first triangle, count, and the sphere about the box centre through the farthest
    vertex, its squared length summed in numpy's order, (x^2 + y^2) + z^2."""
    chunks = np.zeros((len(leaves), 12))
    for c in range(len(leaves)):
        start, count = leaves[c, 0], leaves[c, 1]
        for a in range(3):
            lo, hi = out[start, 0, a], out[start, 0, a]
            for t in range(start, start + count):
                for v in range(3):
                    lo, hi = min(lo, out[t, v, a]), max(hi, out[t, v, a])
            chunks[c, a], chunks[c, 3 + a] = lo, hi
            chunks[c, 8 + a] = (lo + hi) / 2
        chunks[c, 6], chunks[c, 7] = first + start, count
        far = 0.0
        for t in range(start, start + count):
            for v in range(3):
                x, y, z = out[t, v, 0] - chunks[c, 8], out[t, v, 1] - chunks[c, 9], out[t, v, 2] - chunks[c, 10]
                far = max(far, math.sqrt((x * x + y * y) + z * z))
        chunks[c, 11] = far * (1 + 1e-12)
    return chunks


def mesh_chunks(tri: np.ndarray, first: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The triangles (F, 3, 3) of one mesh reordered into spatially compact chunks of at most
    MESH_CHUNK, and each chunk as :func:`screen` reads it: (C, 12) box lo (3), hi (3), first
    triangle (offset by ``first``), count, a bounding sphere's centre (3) and radius.

    Chunks come from halving the triangles at the median of their centroids along the widest
    axis, recursively, so a capsule far from most of a large mesh skips it chunk by chunk.
    """
    order, leaves = _chunk_order(np.ascontiguousarray(tri.mean(axis=1)), MESH_CHUNK)
    out = np.ascontiguousarray(tri[order]) if len(order) else tri.copy()
    if leaves[:, 1].min() == 0:
        raise ValueError("a mesh needs at least one triangle")     # numpy's min of nothing, as before
    return out, _chunk_boxes(out, leaves, float(first))


def pack_shapes(shapes: Sequence[Capsule | Box]) -> tuple[np.ndarray, np.ndarray]:
    """The body shapes as :func:`screen` reads them.

    Returns
    -------
    shape_f : (S, 7) float, a capsule's end points and radius, or a box's centre and half
        extents (then 0) in its frame [m]
    shape_i : (S, 2) int64, the shape's frame index and SHAPE_CAPSULE or SHAPE_BOX
    """
    shape_f = np.zeros((len(shapes), 7))
    shape_i = np.zeros((len(shapes), 2), dtype=np.int64)
    for s, sh in enumerate(shapes):
        if isinstance(sh, Capsule):
            shape_f[s] = [*sh.p0, *sh.p1, sh.radius]
            shape_i[s] = (sh.frame, SHAPE_CAPSULE)
        else:
            shape_f[s] = [*sh.center, *sh.half_extents, 0.0]
            shape_i[s] = (sh.frame, SHAPE_BOX)
    return shape_f, shape_i
