"""Collision checking of a body (capsules and boxes on a kinematic tree) against a scene.

:class:`CollisionChecker` is the one place where a body meets a scene. Its verdict for a posture
is, by construction, the verdict of a plain loop over every (shape, obstacle part) pair and,
with ``self_collision``, every pair of :meth:`Body.self_collision_pairs`, asking python-fcl:

* ``margin == 0``: a pair collides when ``fcl.collide`` reports a contact. Exact touching is
  FCL's call and depends on the pair (a sphere touching a capsule collides, a capsule touching
  a box face does not); a gap of 1e-6 m is free and a penetration of 1e-6 m a collision;
* ``margin > 0``: a pair collides when ``fcl.collide`` reports a contact or ``fcl.distance``
  is below ``margin``. For penetrating objects FCL's distance is usually <= 0 (``-1.0`` for most
  shape pairs, the negative depth for capsule-capsule), but for penetrations of ~0.1 mm it can
  come out positive (measured for capsule-box), which is why ``collide`` is asked too: without
  it a posture could be free at a margin of 1 mm and in collision at margin 0.

FCL's distances for pairs it solves with GJK (capsule-box, capsule-cylinder, anything-prism)
overestimate: measured up to ~8 % at 1 cm (capsule-box, 9.8 mm reported as 10.6 mm), i.e. a
margin is enforced only to about that accuracy. Spheres and capsule-capsule are exact.

:func:`reference_in_collision` is that plain loop, with fresh FCL objects; the tests compare the
checker against it.

Speed comes from doing less, not from changing the answer:

* FCL objects (body shapes and obstacle parts) are built once per process, lazily, and
  afterwards only the transforms of the body shapes are set (``setRotation``/``setTranslation``);
  request/result objects are reused.
* One compiled call per posture (:func:`kinematics.scene.collision_kernels.screen`) screens
  every pair first: bounding boxes, then exact distances of body capsules to obstacle spheres,
  capsules, boxes and cylinders and to each other. A pair apart by more than
  ``margin + PREFILTER_BAND`` is free (FCL's distance can only be larger, so FCL says free too);
  a penetration deeper than ``PREFILTER_BAND`` is a collision (``fcl.collide`` says so: it is
  accurate to ~1e-6 m). Convex prism pieces are bounded by separating axes against capsules and
  boxes, meshes measured triangle by triangle against capsules, with the same thresholds.
  Everything else (body boxes against the other kinds and meshes, and measured pairs from
  ``-PREFILTER_BAND`` to ``margin + PREFILTER_BAND``) goes to FCL. The band (10 um) is ten
  times FCL's collide tolerance and far above the kernel's errors (~1e-9 m), so every pair the kernel
  decides is one FCL decides the same way: the verdict is FCL's. ``prefilter=False`` switches
  the screening off (every pair to FCL); the tests check both against
  :func:`reference_in_collision`.
* A batch of postures is screened in one compiled loop
  (:func:`kinematics.scene.collision_kernels.screen_many`); only the postures the screening
  leaves undecided come back to Python for FCL. :meth:`CollisionChecker.first_free` screens in
  the caller's order and stops at the first free one. Postures that differ from a collision-free
  one only in some frames (the planner's goal postures: only the active joints move) are
  screened only for the pairs with a shape on those frames (``CollisionChecker.check_moved``;
  ``check_over`` builds each one's frames over the free posture's as it screens it).

Meshes are surfaces for FCL (see :mod:`kinematics.scene`): a shape wholly inside a closed mesh,
touching none of its triangles, is not in collision. Prisms and primitives are solids.

A checker is not thread-safe (the FCL objects carry the transforms of the last posture): use one
per thread. It pickles (dropping the FCL state, rebuilt on first use in the new process).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_finite_number, fail, is_int
from kinematics.model import Body, Box, Capsule, KinematicTree
from kinematics.scene.collision_kernels import (
    NON_FINITE,
    PART_MESH,
    PART_PARAMETERS,
    PART_PRISM,
    PROVEN_HIT,
    SceneArrays,
    pack_shapes,
    part_parameters,
    prism_pieces,
    screen,
    screen_many,
    screen_many_moved,
    screen_moved,
)
from kinematics.scene.derived import mesh_world_chunks, obstacle_fcl_parts
from kinematics.scene.over_kernels import screen_over_moved
from kinematics.scene.scene import Obstacle, ObstacleKind, Scene

# Pairs the kernel proves apart by more than margin + PREFILTER_BAND [m], or penetrating by
# more than PREFILTER_BAND, skip FCL; those in between go to FCL. cedo's choice: ten times
# FCL's collide tolerance (~1e-6 m, test_near_contact_the_kernel_agrees_with_fcl), far above
# the kernel's rounding (~1e-9 m), far below a margin. Why not wider: a greedy descent slides
# along obstacles, and at 1e-4 m a maintenance design sent ~80 pairs to FCL (at 1e-5 m, ~4).
PREFILTER_BAND = 1e-5


@dataclass(frozen=True, eq=False)
class CollisionReport:
    """The result of :meth:`CollisionChecker.check`.

    Attributes
    ----------
    in_collision : (N,) bool
        Whether each posture is in collision (closer than ``margin`` when margin > 0).
    min_distance : (N,) float or None
        Only when asked (``distance=True``), else None: the smallest ``fcl.distance`` over every
        pair (all pairs, no prefilter) [m]. <= 0 when some pair is in contact: FCL gives ``-1.0``
        or a negative depth for penetration, not a signed distance, and a pair ``fcl.collide``
        reports in contact counts as at most 0 even where FCL's distance says a hair more.
        +inf when there is no pair (empty scene and no self-collision pairs).
    pairs_tested : int
        Number of pairs sent to FCL (each one collide call, plus a distance call when
        margin > 0 or distance=True), over all postures.
    """

    in_collision: np.ndarray
    min_distance: np.ndarray | None
    pairs_tested: int


# --------------------------------------------------------------------------- body shapes for FCL
def shape_local_pose(shape: Capsule | Box) -> np.ndarray:
    """Pose (4, 4) of the FCL geometry of ``shape`` in the shape's frame.

    FCL capsules lie along their own z, centred on their origin; boxes are centred on theirs.
    """
    L = np.eye(4)
    if isinstance(shape, Box):
        L[:3, 3] = shape.center
        return L
    d = shape.p1 - shape.p0
    length = float(np.linalg.norm(d))
    L[:3, 3] = (shape.p0 + shape.p1) / 2
    if length > 0.0:
        z = d / length
        # crossing with an axis far from z keeps the perpendicular well conditioned
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        L[:3, 0], L[:3, 1], L[:3, 2] = x, np.cross(z, x), z
    return L


def shape_geometry(shape: Capsule | Box) -> fcl.CollisionGeometry:
    """A fresh FCL geometry for a body shape (a capsule of zero length is a sphere)."""
    if isinstance(shape, Box):
        return fcl.Box(*(2.0 * np.asarray(shape.half_extents, float)))
    length = float(np.linalg.norm(shape.p1 - shape.p0))
    if length == 0.0:
        return fcl.Sphere(float(shape.radius))
    return fcl.Capsule(float(shape.radius), length)


def _check_body(body) -> Body:
    if not isinstance(body, Body):
        raise fail("body", body, "expected a kinematics.model.body.Body")
    for s in body.shapes:
        if not is_int(s.frame) or s.frame < 0:
            raise fail(f"body shape {s.name!r}.frame", s.frame, "expected a frame index >= 0")
    return body


def _check_frames(T, body: Body) -> np.ndarray:
    """T as a C-contiguous float64 (N, F, 4, 4) array covering every shape's frame."""
    if not (isinstance(T, np.ndarray) and T.dtype == np.float64 and T.flags.c_contiguous):
        try:
            T = np.ascontiguousarray(T, dtype=np.float64)
        except (TypeError, ValueError):
            raise fail("T", T, "expected an (N, n+1, 4, 4) array of frames from KinematicTree.fk") from None
    need = 1 + max((s.frame for s in body.shapes), default=0)
    if T.ndim != 4 or T.shape[2:] != (4, 4) or T.shape[1] < need:
        raise fail("T", f"array of shape {T.shape}",
                   f"expected (N, n+1, 4, 4) frames from KinematicTree.fk with n+1 >= {need} "
                   "(the body's highest frame index + 1)")
    return T


def _non_finite(T: np.ndarray) -> Exception:
    return fail("T", f"array of shape {T.shape} with NaN/inf", "every frame must be finite (no NaN or inf)")


def reference_in_collision(scene: Scene, body: Body, T: ArrayLike, self_collision: bool = False,
                           margin: float = 0.0) -> np.ndarray:
    """The plain verdict: fresh FCL objects, one FCL call per pair, no prefilter.

    Parameters
    ----------
    scene : Scene
    body : Body
    T : (N, n+1, 4, 4) float, world frames from ``KinematicTree.fk``
    self_collision : bool, also test ``body.self_collision_pairs()``
    margin : float >= 0 [m]; 0 asks ``fcl.collide``, > 0 asks
        ``fcl.collide or fcl.distance < margin`` (see the module docstring)

    Returns
    -------
    (N,) bool
    """
    if not isinstance(scene, Scene):
        raise fail("scene", scene, "expected a kinematics.scene.Scene")
    body = _check_body(body)
    T = _check_frames(T, body)
    if not np.all(np.isfinite(T)):
        raise _non_finite(T)
    margin = check_finite_number("margin", margin, low=0.0)
    obstacles = [obj for o in scene.obstacles for obj in o.fcl_objects()]
    geoms = [shape_geometry(s) for s in body.shapes]
    local = [shape_local_pose(s) for s in body.shapes]
    pairs = body.self_collision_pairs() if self_collision else []

    def hit(a, b) -> bool:
        touching = fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
        if margin == 0.0:
            return touching
        return touching or fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()) < margin

    out = np.zeros(len(T), dtype=bool)
    for k in range(len(T)):
        objs = []
        for s, g, L in zip(body.shapes, geoms, local, strict=True):
            W = T[k, s.frame] @ L
            objs.append(fcl.CollisionObject(g, fcl.Transform(W[:3, :3], W[:3, 3])))
        hits = [hit(a, o) for a in objs for o in obstacles] + [hit(objs[i], objs[j]) for i, j in pairs]
        out[k] = any(hits)
    return out


def _body_arrays(body: Body) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(shape_f, shape_i) of ``pack_shapes`` and the (S, 4, 4) shape local poses of a body, kept
    by the body (a Body is immutable; a mannequin's serves every design's checkers). Shared: never
    written to (writable, as numba compiles its kernels for writable arrays)."""
    def build() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape_f, shape_i = pack_shapes(body.shapes)
        local = np.array([shape_local_pose(sh) for sh in body.shapes]).reshape(len(body.shapes), 4, 4)
        return shape_f, shape_i, local
    return body.derived(("collision.body_arrays",), build)


def _obstacle_arrays(scene: Scene, obstacles: tuple) -> tuple:
    """The kernels' view of a scene's obstacles (part AABBs, kinds, parameters, prism vertices,
    mesh triangles and chunks) and each part's obstacle index, kept by the scene per set of its
    obstacles: the checkers of a design's members share it (Obstacles are immutable; a scene
    that grows gets a new set). Never written to."""
    held = scene.derived(("collision.obstacle_arrays",), dict)     # ids -> (obstacles, arrays)
    key = tuple(id(o) for o in obstacles)
    hit = held.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], obstacles, strict=True)):
        return hit[1]
    aabbs = [o.part_aabbs() for o in obstacles]
    parts = np.concatenate(aabbs) if obstacles else np.zeros((0, 2, 3))
    kinds, params, verts, tris, chunks = [], [], [], [], []
    for o, box in zip(obstacles, aabbs, strict=True):
        if o.kind == ObstacleKind.PRISM:            # one entry per convex piece
            for V in prism_pieces(o):
                g = np.zeros(PART_PARAMETERS)
                g[:2] = sum(len(v) for v in verts), len(V) // 2
                kinds.append(PART_PRISM)
                params.append(g)
                verts.append(V)
            continue
        if o.kind == ObstacleKind.MESH:
            g = np.zeros(PART_PARAMETERS)
            tri, ch = mesh_world_chunks(o)
            ch = ch.copy()
            ch[:, 6] += sum(len(t) for t in tris)      # its first triangle, after the meshes before
            g[:2] = sum(len(c) for c in chunks), len(ch)
            kinds.append(PART_MESH)
            params.append(g)
            tris.append(tri)
            chunks.append(ch)
            continue
        for _ in range(len(box)):
            code, g = part_parameters(o)
            kinds.append(code)
            params.append(g)
    got = (parts, np.array(kinds, dtype=np.int64), np.array(params).reshape(-1, PART_PARAMETERS),
           np.concatenate(verts) if verts else np.zeros((0, 3)), np.concatenate(tris) if tris else np.zeros((0, 3, 3)),
           np.concatenate(chunks) if chunks else np.zeros((0, 12)),
           tuple(i for i, box in enumerate(aabbs) for _ in range(len(box))))
    held[key] = (obstacles, got)           # the obstacles are held: their ids stay theirs
    return got


def _body_geometries(body: Body) -> tuple:
    """The FCL geometries of a body's shapes, kept by the body (never pickled): only FCL reads
    them, so the CollisionObjects of every checker of the body (one per design) share them."""
    return body.derived(("collision.body_geometries",), lambda: tuple(shape_geometry(s) for s in body.shapes))


class _FclState:
    """Per-process FCL objects of a checker (never pickled)."""

    __slots__ = ("shapes", "parts", "request", "result", "drequest", "dresult")

    def __init__(self, body: Body, obstacles: Sequence[Obstacle]) -> None:
        self.shapes = [fcl.CollisionObject(g, fcl.Transform()) for g in _body_geometries(body)]
        self.parts = [obj for o in obstacles for obj in obstacle_fcl_parts(o)]
        self.request = fcl.CollisionRequest()
        self.result = fcl.CollisionResult()
        self.drequest = fcl.DistanceRequest()
        self.dresult = fcl.DistanceResult()


# --------------------------------------------------------------------------- the checker
class CollisionChecker:
    """Checks postures of a body against a scene (and, optionally, against itself).

    Parameters
    ----------
    scene : Scene
        Its obstacles are copied at construction: later additions to the scene are not seen.
    body : Body
        Capsules and boxes, each fixed in one frame of the tree (frame 0 the base, j+1 joint j).
    self_collision : bool
        Also test the shape pairs of ``body.self_collision_pairs()`` (different, non-adjacent parts).
    margin : float >= 0 [m]
        Clearance: a posture is in collision when a pair touches (``fcl.collide``) or, for
        margin > 0, is closer than ``margin`` (``fcl.distance``).
    prefilter : bool
        Screen pairs in the compiled kernel first (default: bounding boxes, then exact distances
        of capsules to spheres, capsules, boxes and cylinders; see the module docstring).
        ``False`` sends every pair to FCL; the verdicts are the same, which the tests check.

    Attributes
    ----------
    scene, body, self_collision, margin, prefilter : as given
    obstacles : tuple of Obstacle, the scene's obstacles when the checker was built
    part_owner : tuple of int, obstacle index of each FCL part (a prism may have several)
    n_pairs : int, pairs per posture before screening
    screen_arrays : SceneArrays, the kernels' view of the shapes, parts, thresholds and buffers
        (for compiled callers that build postures and screen them in one loop, as the planner's
        greedy step does; rows the screening leaves for FCL are judged by :meth:`fcl_rows_collide`)
    """

    def __init__(self, scene: Scene, body: Body, *, self_collision: bool = False, margin: float = 0.0,
                 prefilter: bool = True) -> None:
        if not isinstance(scene, Scene):
            raise fail("scene", scene, "expected a kinematics.scene.Scene")
        self.body = _check_body(body)
        if not isinstance(self_collision, (bool, np.bool_)):
            raise fail("self_collision", self_collision, "expected True or False")
        if not isinstance(prefilter, (bool, np.bool_)):
            raise fail("prefilter", prefilter, "expected True or False")
        self.scene = scene
        self.self_collision = bool(self_collision)
        self.margin = check_finite_number("margin", margin, low=0.0)
        self.prefilter = bool(prefilter)
        self.obstacles = scene.obstacles

        shapes = self.body.shapes
        S = len(shapes)
        self._shape_f, self._shape_i, self._local = _body_arrays(self.body)
        self._frames = self._shape_i[:, 0].copy()
        (self._parts, self._part_kind, self._part_f, self._prism_v, self._mesh_t, self._mesh_c,
         self.part_owner) = _obstacle_arrays(scene, self.obstacles)
        pairs = self.body.self_collision_pairs() if self.self_collision else []
        self._spairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self._reach = self.margin + PREFILTER_BAND if self.prefilter else math.inf
        self._free_above = self.margin + PREFILTER_BAND
        # Only penetration is proven in the kernel: between 0 and the margin FCL's distance is
        # the judge, and it may differ from the exact one by far more than the band.
        self._hit_below = -PREFILTER_BAND
        self._buf = np.zeros((S * len(self._parts) + len(self._spairs), 2), dtype=np.int64)
        self._R = np.zeros((S, 3, 3))
        self._t = np.zeros((S, 3))
        self._need = 1 + max((sh.frame for sh in shapes), default=0)
        self._verdict = np.zeros(64, dtype=np.int64)
        self._fcl: _FclState | None = None
        self.screen_arrays = SceneArrays(self._shape_f, self._shape_i, self._local, self._parts, self._part_kind,
                                         self._part_f, self._prism_v, self._mesh_t, self._mesh_c, self._spairs,
                                         self._free_above, self._hit_below, self._reach, self.prefilter, self._buf,
                                         self._R, self._t)

    # ----------------------------------------------------------------- state
    @property
    def n_pairs(self) -> int:
        """Number of pairs a posture has before the prefilter (shape-part plus self pairs)."""
        return len(self._buf)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_fcl"] = None                       # python-fcl objects do not pickle
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def _state(self) -> _FclState:
        if self._fcl is None:
            self._fcl = _FclState(self.body, self.obstacles)
        return self._fcl

    def __repr__(self) -> str:
        return (f"CollisionChecker(scene={self.scene.name!r}, shapes={len(self.body.shapes)}, "
                f"obstacle_parts={len(self._parts)}, self_collision={self.self_collision}, margin={self.margin:g})")

    # ----------------------------------------------------------------- one posture
    def _screen(self, T: np.ndarray, k: int) -> int:
        """Pairs of posture k left for FCL (in ``self._buf``), or PROVEN_HIT."""
        n = screen(T, k, self.screen_arrays)
        if n == NON_FINITE:
            raise _non_finite(T)
        return n

    def _screen_many(self, T: np.ndarray, ks: np.ndarray, stop: bool) -> np.ndarray:
        """Verdicts of the postures ks screened (see :func:`screen_many`; with ``stop``, up to
        the first free or undecided one); raises at a non-finite posture."""
        if len(self._verdict) < len(ks):
            self._verdict = np.zeros(max(len(ks), 2 * len(self._verdict)), dtype=np.int64)
        done = screen_many(T, ks, self.screen_arrays, self._verdict, stop)
        verdict = self._verdict[:done]
        if done and verdict[-1] == NON_FINITE:
            raise _non_finite(T)
        return verdict

    def _hit(self, st: _FclState, n: int) -> tuple[bool, int]:
        """Whether any of the first n screened pairs collides; (hit, pairs tested).

        The shapes' world poses are those :func:`screen` left in ``self._R``, ``self._t``.
        """
        shapes, parts, R, t = st.shapes, st.parts, self._R, self._t
        M = len(parts)
        posed = [False] * len(shapes)
        tested = 0
        margin = self.margin
        collide, distance = fcl.collide, fcl.distance
        request, result, drequest, dresult = st.request, st.result, st.drequest, st.dresult
        for s, o in self._buf[:n].tolist():
            a = shapes[s]
            if not posed[s]:
                a.setRotation(R[s])
                a.setTranslation(t[s])
                posed[s] = True
            if o < M:
                b = parts[o]
            else:
                o -= M
                b = shapes[o]
                if not posed[o]:
                    b.setRotation(R[o])
                    b.setTranslation(t[o])
                    posed[o] = True
            tested += 1
            if collide(a, b, request, result) > 0:
                result.contacts.clear()        # a reused result would keep every contact
                return True, tested
            if margin > 0.0 and distance(a, b, drequest, dresult) < margin:
                return True, tested
        return False, tested

    def _min_distance(self, st: _FclState, Tk: np.ndarray) -> tuple[float, int]:
        """Smallest fcl.distance over every pair of one posture (no prefilter); (distance, calls)."""
        W = np.matmul(Tk[self._frames], self._local)
        for s, a in enumerate(st.shapes):
            a.setRotation(W[s, :3, :3])
            a.setTranslation(W[s, :3, 3])
        pairs = [(a, b) for a in st.shapes for b in st.parts]
        pairs += [(st.shapes[i], st.shapes[j]) for i, j in self._spairs.tolist()]
        best = math.inf
        for a, b in pairs:
            d = fcl.distance(a, b, st.drequest, st.dresult)
            if d > 0.0 and fcl.collide(a, b, st.request, st.result) > 0:
                st.result.contacts.clear()
                d = 0.0                        # shallow penetration FCL's GJK measured as a gap
            best = min(best, d)
        return best, len(pairs)

    def fcl_parts(self) -> list:
        """This process's FCL objects of the obstacle parts, in :attr:`part_owner` order (only
        read: they are the checker's own)."""
        return self._state().parts

    def posed_shape(self, T: np.ndarray, s: int) -> fcl.CollisionObject:
        """The FCL object of body shape ``s`` placed in the posture of frames T (n+1, 4, 4): the
        checker's own, moved (valid until the checker is next used)."""
        W = T[self._frames[s]] @ self._local[s]
        a = self._state().shapes[s]
        a.setRotation(W[:3, :3])
        a.setTranslation(W[:3, 3])
        return a

    def colliding_pairs(self, T: ArrayLike) -> tuple[tuple[str, str], ...]:
        """The pairs in collision in one posture (frames T (n+1, 4, 4) or (1, n+1, 4, 4)), as
        (body shape, obstacle) names, or (shape, shape) for the body's own pairs, in the order
        of the body's shapes: what a message names. Every pair goes to FCL, with this checker's
        margin (a failed plan asks it once; no screening)."""
        T = np.asarray(T, dtype=float)
        T = self._frames_of(T[None] if T.ndim == 3 else T)
        if len(T) != 1:
            raise fail("T", f"frames of {len(T)} postures", "expected the frames of one posture")
        if not np.all(np.isfinite(T)):
            raise _non_finite(T)
        st = self._state()
        W = np.matmul(T[0][self._frames], self._local)
        for s, a in enumerate(st.shapes):
            a.setRotation(W[s, :3, :3])
            a.setTranslation(W[s, :3, 3])
        names = [sh.name for sh in self.body.shapes]
        pairs = [(s, o) for s in range(len(names)) for o in range(len(st.parts))]
        out = []
        for s, o in pairs:
            if self._pair_hit(st, st.shapes[s], st.parts[o]):
                item = (names[s], self.obstacles[self.part_owner[o]].name)
                if item not in out:          # a prism's pieces: one obstacle
                    out.append(item)
        for i, j in self._spairs.tolist():
            if self._pair_hit(st, st.shapes[i], st.shapes[j]):
                out.append((names[i], names[j]))
        return tuple(out)

    def _pair_hit(self, st: _FclState, a, b) -> bool:
        if fcl.collide(a, b, st.request, st.result) > 0:
            st.result.contacts.clear()
            return True
        return self.margin > 0.0 and fcl.distance(a, b, st.drequest, st.dresult) < self.margin

    def _frames_of(self, T) -> np.ndarray:
        if not (isinstance(T, np.ndarray) and T.dtype == np.float64 and T.flags.c_contiguous
                and T.ndim == 4 and T.shape[1] >= self._need and T.shape[2:] == (4, 4)):
            T = _check_frames(T, self.body)
        return T

    # ----------------------------------------------------------------- public
    def check(self, T: ArrayLike, *, distance: bool = False) -> CollisionReport:
        """Check every posture.

        Parameters
        ----------
        T : (N, n+1, 4, 4) float, world frames from ``KinematicTree.fk``
        distance : bool, also compute ``min_distance`` (slower: every pair goes to fcl.distance)

        Returns
        -------
        CollisionReport
        """
        T = self._frames_of(T)
        st = self._state()
        N = len(T)
        tested = 0
        if distance:
            hit = np.zeros(N, dtype=bool)
            dist = np.full(N, math.inf)
            for k in range(N):
                n = self._screen(T, k)
                if n == PROVEN_HIT:
                    hit[k] = True
                elif n > 0:
                    hit[k], t = self._hit(st, n)
                    tested += t
                dist[k], t = self._min_distance(st, T[k])
                tested += t
            return CollisionReport(in_collision=hit, min_distance=dist, pairs_tested=tested)
        verdict = self._screen_many(T, np.arange(N, dtype=np.int64), stop=False)
        hit = verdict == PROVEN_HIT
        for k in np.flatnonzero(verdict > 0).tolist():     # undecided: FCL, its pairs screened again
            hit[k], t = self._hit(st, self._screen(T, k))
            tested += t
        return CollisionReport(in_collision=hit, min_distance=None, pairs_tested=tested)

    def check_moved(self, T: np.ndarray, frames: np.ndarray) -> CollisionReport:
        """:meth:`check` of postures whose frames outside ``frames`` ((n+1,) bool, the frames that
        may differ) are bitwise those of one collision-free posture: only the pairs with a shape
        on a frame that may differ are screened and sent to FCL, the others being free as they
        are there. The same verdicts as :meth:`check`; ``pairs_tested`` can only be smaller.
        Only for callers that know the other frames are such a posture's (no test here)."""
        T = self._frames_of(T)
        st = self._state()
        moved = np.ascontiguousarray(np.asarray(frames, dtype=bool)[self._frames])
        N = len(T)
        if len(self._verdict) < N:
            self._verdict = np.zeros(max(N, 2 * len(self._verdict)), dtype=np.int64)
        done = screen_many_moved(T, np.arange(N, dtype=np.int64), moved, self.screen_arrays, self._verdict)
        verdict = self._verdict[:done]
        if done and verdict[-1] == NON_FINITE:
            raise _non_finite(T)
        hit = verdict == PROVEN_HIT
        tested = 0
        for k in np.flatnonzero(verdict > 0).tolist():     # undecided: FCL on its masked rows, screened again
            n = screen_moved(T, k, moved, self.screen_arrays)
            hit[k], t = self._hit(st, n)
            tested += t
        return CollisionReport(in_collision=hit, min_distance=None, pairs_tested=tested)

    def check_over(self, tree: KinematicTree, T0: np.ndarray, Q: np.ndarray, frames: np.ndarray) -> CollisionReport:
        """:meth:`check_moved` of the postures Q (N, n), finite, whose frames are T0's (n+1, 4, 4;
        one collision-free posture's, of ``tree``) with those in ``frames`` ((n+1,) bool, frame 0
        not among them) built for each row: built and screened row by row in one scratch
        (:func:`kinematics.scene.over_kernels.screen_over_moved`), never all written out. The
        same verdicts and pairs tested as :meth:`check_moved` of the frames built in full."""
        frames = np.asarray(frames, dtype=bool)
        st = self._state()
        moved = np.ascontiguousarray(frames[self._frames])
        build = np.ascontiguousarray(frames[1:])
        S = np.array(T0, dtype=float)[None]
        N = len(Q)
        if len(self._verdict) < N:
            self._verdict = np.zeros(max(N, 2 * len(self._verdict)), dtype=np.int64)
        hit = np.zeros(N, dtype=bool)
        tested = at = 0
        while at < N:
            done = screen_over_moved(S, tree.arrays, Q, at, build, moved, self.screen_arrays, self._verdict)
            n = int(self._verdict[done - 1])
            if n == NON_FINITE:
                raise fail("Q", f"array of shape {Q.shape} with NaN/inf", "every posture must be finite")
            hit[at:done] = self._verdict[at:done] == PROVEN_HIT
            if n > 0:                                 # the last row's pairs for FCL are in the buffers
                hit[done - 1], t = self._hit(st, n)
                tested += t
            at = done
        return CollisionReport(in_collision=hit, min_distance=None, pairs_tested=tested)

    def screen_inputs(self) -> SceneArrays:
        """Deprecated since 0.2: the attribute :attr:`screen_arrays` (the same arrays, named)."""
        warnings.warn("CollisionChecker.screen_inputs() is CollisionChecker.screen_arrays since 0.2; "
                      "read the attribute", DeprecationWarning, stacklevel=2)
        return self.screen_arrays

    def fcl_rows_collide(self, n: int) -> bool:
        """Whether any of the n pairs the last screening left (in its buffers) collides in FCL."""
        return self._hit(self._state(), n)[0]

    def first_free(self, T: ArrayLike, order: Sequence[int]) -> tuple[int, int]:
        """The first collision-free posture of ``T[order[0]], T[order[1]], ...``.

        Postures are checked one at a time in the given order; the search stops at the first free
        one, so the answer equals that of checking all and taking the first free in ``order``.

        Parameters
        ----------
        T : (N, n+1, 4, 4) float, world frames from ``KinematicTree.fk``
        order : sequence of int, indices into T (0 <= i < N; repeats allowed)

        Returns
        -------
        index : int, the index into T of the first free posture, or -1 if all collide
        n_checked : int, how many postures were checked (1-based position of ``index`` in
            ``order``, or ``len(order)`` when all collide)

        Only the postures checked are read: a NaN in a frame a shape uses raises InputError
        when its posture is reached, not before.
        """
        T = self._frames_of(T)
        ks = _check_order(order, len(T))
        st = self._state()
        at = 0
        while at < len(ks):
            rest = ks[at:]
            verdict = self._screen_many(T, rest, stop=True)
            done, n = len(verdict), int(verdict[-1])
            at += done
            # the kernel stopped at a free posture or at one FCL must judge (its rows are in _buf)
            if n == 0 or (n > 0 and not self._hit(st, n)[0]):
                return int(rest[done - 1]), at
        return -1, len(ks)


def _check_order(order, N: int) -> np.ndarray:
    if type(order) is np.ndarray and order.dtype == np.int64 and order.ndim == 1 and order.size:
        if order.min() >= 0 and order.max() < N:        # the planner's case, checked cheaply
            return order if order.flags.c_contiguous else np.ascontiguousarray(order)
    if isinstance(order, np.ndarray):
        arr = order
    else:
        try:
            arr = np.asarray(order)
        except (TypeError, ValueError):
            raise fail("order", order, "expected a sequence of posture indices") from None
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.ndim != 1 or not (np.issubdtype(arr.dtype, np.integer) and arr.dtype != np.bool_):
        raise fail("order", order, "expected a 1-D sequence of integer indices into T")
    ks = np.ascontiguousarray(arr, dtype=np.int64)
    lo, hi = int(ks.min()), int(ks.max())
    if lo < 0 or hi >= N:
        raise fail("order", f"indices in {lo}..{hi}", f"expected indices into T in 0..{N - 1}")
    return ks
