"""Visibility: how much of an object the eyes see, frame by frame along a trajectory (paper 2.3.1).

:func:`object_visibility` grades an object (:class:`ergo.sight.SightTarget`: weighted surface
samples): in each frame, the share of the samples' weight that is seen, each sample counted
with its field weight (:mod:`ergo.visual_field`: eye rotation, facing, and for displays the
zone below eye level and the viewing distance) when the ray from the eyes to it meets no
obstacle of the scene and no shape of the person's own body first. The body's shapes are the
capsules and boxes the collision checker uses (``ArticulatedModel.body``), posed by the frame's
forward kinematics; a shape that contains the eyes (the head) is not an occluder.

:func:`visibility` is the point test of one ray per frame (a point inside the view cone and not
occluded), kept for points and for the fixed-eye observer of a robot.

Rays are infinite: the first hit distance is compared with the target distance, so an obstacle
behind the target does not hide it, and a target lying on an obstacle's surface (a screen's
face) is seen. The scene's obstacles are met in one compiled pass over the rays
(:func:`ergo.raycast.ray_hits`), the body's capsules in another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_array, check_finite_number, fail
from kinematics.model import ArticulatedModel, Box, Capsule
from kinematics.model.body import world_point_pairs
from kinematics.scene import Scene

from .raycast import outside_cone, ray_hits, run_cone, scene_hits, scene_pack, slab_entry
from .sight import SAMPLE_TOLERANCE, SightTarget
from .visual_field import OPTIMUM_EYE_ROTATION_DEG, field_weights, rays_to

# Default half-angle of the view cone: 35 deg, the largest eye rotation from the normal line of
# sight without turning the head (MIL-STD-1472, visual fields: optimum 15 deg, maximum 35 deg).
DEFAULT_HALF_ANGLE = math.radians(35.0)
# Up to this eye rotation a sample counts whole; it fades to 0 at the half-angle (MIL-STD-1472,
# optimum 15 deg; ergo.visual_field).
DEFAULT_OPTIMUM_ANGLE = math.radians(OPTIMUM_EYE_ROTATION_DEG)
# What body_ray_hits reads of each body (_body_arrays), weakly by body.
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


# --------------------------------------------------------------------------- the body as an occluder
@numba.njit(cache=True, nogil=True)
def _segment_dist2(px, py, pz, ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    """Squared distance of p to the segment a-b."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    L2 = ux * ux + uy * uy + uz * uz
    s = ((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / L2 if L2 > 0.0 else 0.0
    s = min(max(s, 0.0), 1.0)
    ex, ey, ez = px - ax - s * ux, py - ay - s * uy, pz - az - s * uz
    return ex * ex + ey * ey + ez * ez


@numba.njit(cache=True, nogil=True)
def _cone_cull(o, d, start, frame, A, B, radius, culled, posed):  # pragma: no cover - compiled
    """The run of rays from ``start`` sharing its frame and origin (the rays from one eye to an
    object's samples): marks in ``culled`` (K,) the capsules whose bounding sphere lies outside
    the cone of the run's directions (``ergo.raycast.outside_cone``), which none of them can
    meet, and returns the run's end. A capsule not ``posed`` (F, K) in the frame is culled: its
    wider sphere lies outside every cone of the frame (``_posed_pairs``), so its own does."""
    end, ax, ay, az, half = run_cone(o, d, frame, start)
    f = frame[start]
    for k in range(A.shape[1]):
        if not posed[f, k]:
            culled[k] = True
            continue
        bound = math.sqrt((B[f, k, 0] - A[f, k, 0]) ** 2 + (B[f, k, 1] - A[f, k, 1]) ** 2
                          + (B[f, k, 2] - A[f, k, 2]) ** 2) / 2 + radius[k]
        culled[k] = outside_cone(o[start, 0], o[start, 1], o[start, 2], ax, ay, az, half,
                                 (A[f, k, 0] + B[f, k, 0]) / 2, (A[f, k, 1] + B[f, k, 1]) / 2,
                                 (A[f, k, 2] + B[f, k, 2]) / 2, bound)
    return end


@numba.njit(cache=True, nogil=True)
def _capsule_hits(o, d, far, frame, A, B, radius, part, skip_part, posed):  # pragma: no cover - compiled
    """Smallest entry t > 0 of each ray o + t d (d unit) into the capsules of its frame.

    far (R,): the distance of each ray's target; A, B (F, K, 3) segment ends, read only where
    ``posed`` (F, K) (``_posed_pairs``: the others are outside every cone of their frame);
    radius (K,);
    part (K,) each capsule's body part; skip_part (R, P) bool, parts not to test, updated in
    place: a part with a capsule holding the ray's origin or its target is skipped.
    inf where no capsule is entered.
    """
    out = np.full(o.shape[0], np.inf)
    # The parts holding a ray's origin, kept while the rays share a frame and an origin (the
    # rays from one eye to every sample): one origin test per frame instead of one per ray.
    # The capsules outside the run's cone of rays are left out of it (_cone_cull): most of the
    # body lies outside the cone from the eyes to an object.
    holds_origin = np.zeros(skip_part.shape[1], dtype=np.bool_)
    culled = np.zeros(A.shape[1], dtype=np.bool_)
    run_end = 0
    for i in range(o.shape[0]):
        f = frame[i]
        ox, oy, oz, dx, dy, dz = o[i, 0], o[i, 1], o[i, 2], d[i, 0], d[i, 1], d[i, 2]
        if i == run_end:
            run_end = _cone_cull(o, d, i, frame, A, B, radius, culled, posed)
            holds_origin[:] = False
            for k in range(A.shape[1]):             # (a capsule not posed lies off the origin)
                if posed[f, k] and _segment_dist2(ox, oy, oz, A[f, k, 0], A[f, k, 1], A[f, k, 2],
                                  B[f, k, 0], B[f, k, 1], B[f, k, 2]) <= radius[k] * radius[k]:
                    holds_origin[part[k]] = True
        qx, qy, qz = ox + far[i] * dx, oy + far[i] * dy, oz + far[i] * dz
        for k in range(A.shape[1]):
            if culled[k]:
                continue
            if holds_origin[part[k]] or _segment_dist2(qx, qy, qz, A[f, k, 0], A[f, k, 1], A[f, k, 2],
                                                       B[f, k, 0], B[f, k, 1], B[f, k, 2]) <= radius[k] * radius[k]:
                skip_part[i, part[k]] = True
        for k in range(A.shape[1]):
            if culled[k] or skip_part[i, part[k]]:
                continue
            r2 = radius[k] * radius[k]
            bx, by, bz = B[f, k, 0] - A[f, k, 0], B[f, k, 1] - A[f, k, 1], B[f, k, 2] - A[f, k, 2]
            ax, ay, az = ox - A[f, k, 0], oy - A[f, k, 1], oz - A[f, k, 2]
            baba = bx * bx + by * by + bz * bz
            bard = bx * dx + by * dy + bz * dz
            baoa = bx * ax + by * ay + bz * az
            rdoa = dx * ax + dy * ay + dz * az
            oaoa = ax * ax + ay * ay + az * az
            a = baba - bard * bard
            if a > 1e-18:                                   # the side: |p - axis|^2 = r^2, 0 < y < |ba|^2
                b = baba * rdoa - baoa * bard
                c = baba * oaoa - baoa * baoa - r2 * baba
                h = b * b - a * c
                if h >= 0.0:
                    t = (-b - math.sqrt(h)) / a
                    y = baoa + t * bard
                    if t > 0.0 and 0.0 < y < baba and t < out[i]:
                        out[i] = t
            for end in range(2):                            # the two spheres
                if end == 0:
                    cx, cy, cz = ax, ay, az
                else:
                    cx, cy, cz = ox - B[f, k, 0], oy - B[f, k, 1], oz - B[f, k, 2]
                b = cx * dx + cy * dy + cz * dz
                h = b * b - (cx * cx + cy * cy + cz * cz - r2)
                if h >= 0.0:
                    t = -b - math.sqrt(h)
                    if t > 0.0 and t < out[i]:
                        out[i] = t
    return out


def _body_arrays(body) -> tuple:
    """What :func:`body_ray_hits` reads of a body, kept by the body (a body never changes):
    the number of parts, each shape's part (S,), the capsules' shape indices (K,), their ends'
    frames and points as ``world_points`` takes them ((2K,), (2K, 3): every p0, then every p1)
    and their radii (K,)."""
    def build() -> tuple:
        parts = list(body.parts)
        part = np.array([parts.index(s.part) for s in body.shapes], dtype=np.int64)
        caps = np.array([k for k, s in enumerate(body.shapes) if isinstance(s, Capsule)], dtype=np.int64)
        frames = np.array([body.shapes[k].frame for k in caps], dtype=np.int64)
        points = np.array([body.shapes[k].p0 for k in caps] + [body.shapes[k].p1 for k in caps]).reshape(-1, 3)
        radius = np.array([body.shapes[k].radius for k in caps])
        # Each capsule's sphere about its frame's origin, holding the sphere about its segment
        # (centre |(p0 + p1) / 2| away, radius |p1 - p0| / 2 + radius), padded far above rounding.
        K = len(caps)
        reach = np.linalg.norm((points[:K] + points[K:]) / 2, axis=1) \
            + np.linalg.norm(points[K:] - points[:K], axis=1) / 2 + radius + 1e-9
        return len(parts), part, caps, (np.concatenate([frames, frames]), points), radius, reach
    return body.derived("ergo.visibility.body_arrays", build)


@numba.njit(cache=True, nogil=True)
def _posed_pairs(o, d, frame, T, cap_frame, reach):  # pragma: no cover - compiled
    """(F, K) bool: the (posture, capsule) pairs that some run of rays of ``_capsule_hits`` (the
    same runs and cones) may meet: the capsule's sphere about its frame's origin (``reach``
    (K,), holding its own bounding sphere) is not outside the run's cone. Only these are posed:
    most of the body lies outside the cone from the eyes to an object in every frame."""
    posed = np.zeros((T.shape[0], cap_frame.shape[0]), dtype=np.bool_)
    i = 0
    while i < o.shape[0]:
        end, ax, ay, az, half = run_cone(o, d, frame, i)
        f = frame[i]
        for k in range(cap_frame.shape[0]):
            j = cap_frame[k]
            if not posed[f, k] and not outside_cone(o[i, 0], o[i, 1], o[i, 2], ax, ay, az, half,
                                                     T[f, j, 0, 3], T[f, j, 1, 3], T[f, j, 2, 3], reach[k]):
                posed[f, k] = True
        i = end
    return posed


def body_ray_hits(model: ArticulatedModel, T: np.ndarray, origins: np.ndarray, directions: np.ndarray,
                  frame: np.ndarray, far: np.ndarray) -> np.ndarray:
    """Distance along each ray to the first shape of the model's own body in the ray's frame.

    T : (F, n+1, 4, 4) the frames of F postures; origins, directions : (R, 3), directions unit;
    frame : (R,) int, the posture of each ray; far : (R,) the distance of each ray's target [m].
    A body part (all its shapes) with a shape containing the ray's origin (the head holding the
    eyes) or its target (the hand around what it grips) does not hide it. Returns (R,) [m], inf
    on no hit.
    """
    shapes = model.body.shapes
    o = np.ascontiguousarray(origins, dtype=float)
    d = np.ascontiguousarray(directions, dtype=float)
    far = np.ascontiguousarray(far, dtype=float)
    frame = np.ascontiguousarray(frame, dtype=np.int64)
    n_parts, part, caps, ends, radius, reach = _body_arrays(model.body)
    skip = np.zeros((len(o), n_parts), dtype=bool)
    boxes = []
    for k, s in enumerate(shapes):
        if isinstance(s, Box):                             # rays in the box's frame
            P = s.world_pose(T)[frame]
            R, c = P[:, :3, :3], P[:, :3, 3]
            lo, ld = np.einsum("rji,rj->ri", R, o - c), np.einsum("rji,rj->ri", R, d)
            lq = lo + ld * far[:, None]
            skip[:, part[k]] |= np.all(np.abs(lo) <= s.half_extents, 1) | np.all(np.abs(lq) <= s.half_extents, 1)
            boxes.append((k, lo, ld))
    best = np.full(len(o), np.inf)
    if len(caps):
        # The ends of the capsules the rays may meet, in one product: each point's own R @ p + t,
        # the same bits (the rest are never read).
        K = len(caps)
        T = np.ascontiguousarray(T, dtype=float)
        posed = _posed_pairs(o, d, frame, T, ends[0][:K], reach)
        f_idx, k_idx = np.nonzero(posed)
        AB = world_point_pairs(T, np.concatenate([f_idx, f_idx]), ends[0][np.concatenate([k_idx, k_idx + K])],
                               ends[1][np.concatenate([k_idx, k_idx + K])])
        A, B = np.zeros((len(T), K, 3)), np.zeros((len(T), K, 3))
        A[f_idx, k_idx], B[f_idx, k_idx] = AB[:len(f_idx)], AB[len(f_idx):]
        best = _capsule_hits(o, d, far, frame, A, B, radius, part[caps], skip, posed)
    for k, lo, ld in boxes:
        t = slab_entry(lo, ld, np.asarray(shapes[k].half_extents))
        best = np.minimum(best, np.where(skip[:, part[k]], np.inf, t))
    return best


# --------------------------------------------------------------------------- graded visibility
@dataclass(frozen=True, eq=False)
class ObjectVisibility:
    """Graded visibility of an object over F frames (S samples).

    per_frame : (F,) float in [0, 1], the weighted share of the object seen in each frame
    field : (F, S) float, each sample's field weight (``ergo.visual_field``)
    occluded_scene, occluded_body : (F, S) bool, the ray met the scene / the body first (only
        rays with a field weight > 0 are cast, and against the body only those the scene does
        not hide; the others are False)
    angle : (F,) float, the object's centre off the line of sight [rad]
    distance : (F,) float, eyes to the object's centre [m]
    """

    per_frame: np.ndarray
    field: np.ndarray
    occluded_scene: np.ndarray
    occluded_body: np.ndarray
    angle: np.ndarray
    distance: np.ndarray

    @property
    def held(self) -> float:
        """The share seen in the last frame (the held posture)."""
        return float(self.per_frame[-1])

    @property
    def motion(self) -> float:
        """The share seen, averaged over the frames of the motion."""
        return float(self.per_frame.mean())


def object_visibility(eyes: ArrayLike, sight: ArrayLike, target: SightTarget, scene: Scene | None, *,
                      half_angle: float = DEFAULT_HALF_ANGLE, optimum_angle: float = DEFAULT_OPTIMUM_ANGLE,
                      body: tuple | None = None) -> ObjectVisibility:
    """How much of ``target`` the eyes see in each of F frames.

    Parameters
    ----------
    eyes : (F, 3) eye positions [m]; sight : (F, 3) lines of sight (need not be unit)
    target : SightTarget; scene : Scene or None
    half_angle : the largest eye rotation [rad], where a sample's weight reaches 0
    optimum_angle : up to this eye rotation [rad] a sample counts whole
    body : (model, T) to count the person's own body as an occluder (T their (F, n+1, 4, 4)
        frames), or None
    """
    if not isinstance(target, SightTarget):
        raise fail("target", type(target).__name__, "expected an ergo.sight.SightTarget")
    E = check_finite_array("eyes", np.atleast_2d(eyes), (None, 3))
    U = check_finite_array("sight", np.atleast_2d(sight), (len(E), 3))
    half_angle = check_finite_number("half_angle", half_angle, low=0.0, high=math.pi, low_open=True)
    optimum_angle = check_finite_number("optimum_angle", optimum_angle, low=0.0, high=math.pi)
    un = np.linalg.norm(U, axis=1)
    if np.any(un < 1e-12):
        raise fail("sight", "a zero vector", "every frame needs a line of sight")
    return _object_visibility(E, U / un[:, None], target, scene, half_angle, optimum_angle, body)


def _object_visibility(E: np.ndarray, U: np.ndarray, target: SightTarget, scene: Scene | None, half_angle: float,
                       optimum_angle: float, body: tuple | None) -> ObjectVisibility:
    """:func:`object_visibility` on checked items: eyes E (F, 3) finite, unit lines of sight U
    (F, 3), the angles checked floats."""
    D, dist = rays_to(E, target.points)                            # (F, S, 3), (F, S) eyes to samples
    # The weights of ergo.visual_field in one compiled pass; the two cosines stay numpy's einsum,
    # whose summation order is its own (the compiled pass gives the numpy weights' bits).
    facing = np.empty((0, 0)) if target.normals is None else -np.einsum("fsk,sk->fs", D, target.normals)
    field = field_weights(np.einsum("fsk,fk->fs", D, U), facing, -D[..., 2], dist, target.display,
                          target.character_height or 0.0, optimum_angle, half_angle)
    cast = field > 0
    occ_scene = np.zeros(field.shape, dtype=bool)
    occ_body = np.zeros(field.shape, dtype=bool)
    if cast.any():
        if scene is not None and scene.obstacles:
            occ_scene = _scene_occlusion(scene, E, D, dist, cast)
        if body is not None:                 # the rays the scene hides need no body (a third)
            model, T = body
            frame, o, d, far = _body_rays(E, D, dist, cast, occ_scene)
            occ_body = _body_verdicts(cast, occ_scene, dist, SAMPLE_TOLERANCE,
                                      body_ray_hits(model, T, o, d, frame, far))
    seen = np.where(occ_scene | occ_body, 0.0, field)
    centre = target.centre
    to_c = centre - E
    dc = np.linalg.norm(to_c, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ca = (to_c * U).sum(1) / dc
    angle = np.where(dc > 1e-12, np.arccos(np.clip(ca, -1.0, 1.0)), 0.0)
    return ObjectVisibility(per_frame=np.clip(seen @ target.weights, 0.0, 1.0), field=field,
                            occluded_scene=occ_scene, occluded_body=occ_body, angle=angle, distance=dc)


@numba.njit(cache=True, nogil=True)
def _body_rays(E, D, dist, cast, hidden):  # pragma: no cover - compiled
    """The rays cast against the body: each cast (frame, sample) the scene does not hide
    (``hidden``), in numpy's ``nonzero`` order: their frames (R,), origins (R, 3), directions
    (R, 3) and targets' distances (R,), copied as they are."""
    F, S = cast.shape
    R = 0
    for f in range(F):
        for s in range(S):
            R += cast[f, s] and not hidden[f, s]
    frame, o, d, far = np.empty(R, dtype=np.int64), np.empty((R, 3)), np.empty((R, 3)), np.empty(R)
    i = 0
    for f in range(F):
        for s in range(S):
            if cast[f, s] and not hidden[f, s]:
                frame[i] = f
                o[i, 0], o[i, 1], o[i, 2] = E[f, 0], E[f, 1], E[f, 2]
                d[i, 0], d[i, 1], d[i, 2] = D[f, s, 0], D[f, s, 1], D[f, s, 2]
                far[i] = dist[f, s]
                i += 1
    return frame, o, d, far


@numba.njit(cache=True, nogil=True)
def _body_verdicts(cast, hidden, dist, tolerance, hits):  # pragma: no cover - compiled
    """(F, S) bool: the body hides each ray of ``_body_rays`` whose hit (R,) lies before its
    sample's distance less ``tolerance``; False elsewhere."""
    F, S = cast.shape
    out = np.zeros((F, S), dtype=np.bool_)
    i = 0
    for f in range(F):
        for s in range(S):
            if cast[f, s] and not hidden[f, s]:
                out[f, s] = hits[i] < dist[f, s] - tolerance
                i += 1
    return out


def _scene_occlusion(scene: Scene, E: np.ndarray, D: np.ndarray, dist: np.ndarray, cast: np.ndarray) -> np.ndarray:
    """(F, S) bool: the cast rays (``cast`` (F, S)) from eyes E (F, 3) along D (F, S, 3) that meet
    the scene before their sample (``dist`` (F, S) away).

    Why not one ray per cast (frame, sample): the eyes hold still over many frames (the arm
    moves, the head does not; about half the frames of a maintenance case), and a ray's hit
    in the scene is a function of its origin and its sample alone. Consecutive frames whose
    eyes are the same bits give the same rays, bit for bit, so each such ray is cast once per
    run of frames (for the union of the run's cast samples) and its verdict read in every frame
    of the run that casts it. (Runs, not every repeat: the eyes come back to a position they
    left in under 1 % of the frames, and runs need no sort.) The rays are gathered and their
    verdicts spread in compiled passes (``_still_eye_rays``, ``_run_verdicts``): the numpy
    glue around the cast was a third of this function's time.
    """
    bits = np.ascontiguousarray(E).view(np.int64)           # the bits: a -0.0 is not merged with 0.0
    run, ray, o, d, reach = _still_eye_rays(bits, np.ascontiguousarray(E), np.ascontiguousarray(D),
                                            np.ascontiguousarray(dist), np.ascontiguousarray(cast),
                                            SAMPLE_TOLERANCE)
    return _run_verdicts(run, ray, cast, scene_hits(o, d, reach, True, *scene_pack(scene)) < reach)


@numba.njit(cache=True, nogil=True)
def _still_eye_rays(bits, E, D, dist, cast, tolerance):  # pragma: no cover - compiled
    """The rays ``_scene_occlusion`` casts: each frame's run of still eyes run (F,), each (run,
    sample)'s ray index ray (n_runs, S) (-1: not cast), in the order of numpy's ``nonzero`` of
    the runs' unions (run, then sample), and those rays: origins o (R, 3) (the run's first
    eyes), unit directions d (R, 3) (``ergo.raycast.ray_hits``'s norm and division, in numpy's
    order, so the same bits) and limits reach (R,) (the sample's distance less ``tolerance``).
    A cast sample lies beyond 1e-12 of the eyes (``field_weights``), so no direction is 0."""
    F, S = cast.shape
    run = np.empty(F, dtype=np.int64)
    first = np.empty(F, dtype=np.int64)
    n_runs = 0
    for f in range(F):
        if f == 0 or bits[f, 0] != bits[f - 1, 0] or bits[f, 1] != bits[f - 1, 1] or bits[f, 2] != bits[f - 1, 2]:
            first[n_runs] = f
            n_runs += 1
        run[f] = n_runs - 1
    ray = np.full((n_runs, S), -1, dtype=np.int64)
    for f in range(F):
        for s in range(S):
            if cast[f, s]:
                ray[run[f], s] = 0
    R = 0
    for r in range(n_runs):
        for s in range(S):
            if ray[r, s] == 0:
                ray[r, s] = R
                R += 1
    o, d, reach = np.empty((R, 3)), np.empty((R, 3)), np.empty(R)
    for r in range(n_runs):
        f = first[r]
        for s in range(S):
            i = ray[r, s]
            if i < 0:
                continue
            dx, dy, dz = D[f, s, 0], D[f, s, 1], D[f, s, 2]
            n = np.sqrt(dx * dx + dy * dy + dz * dz)
            o[i, 0], o[i, 1], o[i, 2] = E[f, 0], E[f, 1], E[f, 2]
            d[i, 0], d[i, 1], d[i, 2] = dx / n, dy / n, dz / n
            reach[i] = dist[f, s] - tolerance
    return run, ray, o, d, reach


@numba.njit(cache=True, nogil=True)
def _run_verdicts(run, ray, cast, verdict):  # pragma: no cover - compiled
    """(F, S) bool: each cast (frame, sample)'s verdict (R,), read from its run's ray."""
    F, S = cast.shape
    out = np.zeros((F, S), dtype=np.bool_)
    for f in range(F):
        for s in range(S):
            if cast[f, s]:
                out[f, s] = verdict[ray[run[f], s]]
    return out


def model_object_visibility(model: ArticulatedModel, Q: ArrayLike, target: SightTarget, scene: Scene | None, *,
                            effector: str = "eyes", half_angle: float = DEFAULT_HALF_ANGLE,
                            optimum_angle: float = DEFAULT_OPTIMUM_ANGLE,
                            self_occlusion: bool = True, frames: np.ndarray | None = None) -> ObjectVisibility:
    """Graded visibility of ``target`` from a model's eyes along postures Q (F, n), the model's
    own body occluding (``self_occlusion``); ``frames`` (F, n+1, 4, 4): ``model.fk(Q)`` when
    the caller has it already."""
    e = model.effector(effector)
    if e.direction is None:
        raise fail("effector", effector, "needs an effector with a line of sight (e.g. 'eyes')")
    Q = model.tree.check_q(Q, "Q")
    T = model.tree.frames(Q, frames)
    return object_visibility(e.position(T), e.world_direction(T), target, scene, half_angle=half_angle,
                             optimum_angle=optimum_angle, body=(model, T) if self_occlusion else None)


def eyes_visibility(model: ArticulatedModel, T: np.ndarray, target: SightTarget, scene: Scene | None,
                     half_angle: float, optimum_angle: float, self_occlusion: bool) -> ObjectVisibility:
    """:func:`model_object_visibility` from the "eyes" on the frames T (F, n+1, 4, 4) of a checked
    path (``ergo.evaluate.score_case``'s): the eyes and lines of sight of a forward kinematics
    are finite and unit before their normalisation, which is kept (the same bits)."""
    e = model.effector("eyes")
    U = e.world_direction(T)
    return _object_visibility(
        e.position(T), U / np.linalg.norm(U, axis=1)[:, None], target, scene,
        check_finite_number("half_angle", half_angle, low=0.0, high=math.pi, low_open=True),
        check_finite_number("optimum_angle", optimum_angle, low=0.0, high=math.pi),
        (model, T) if self_occlusion else None)
