"""A plain reference implementation of the greedy SOO planner (paper Fig. 1), optionally with
step escalation (Fig. 3 / Fig. 12) as its only intervention.

It is written from the rule, not from ``kinematics.planning``'s internals, and does everything the
slow, obvious way, so that the fast planner can be checked against it (same trajectory, same
status) and timed against it (``bench/planner.py``):

* candidates: q + dq then q - dq for each active joint in increasing index; those with any joint
  outside its limits are dropped;
* frames: the full ``tree.fk`` of every candidate (no incremental FK);
* objective: D = sum_k w_k e_k, e_k the Euclidean distance of a hand to its target [m] or the
  angle between the eyes' line of sight and the direction to the gaze target [rad], computed
  here from the effector's frame, offset and direction;
* collision: EVERY candidate, one ``fcl.collide`` call per (candidate, body shape, obstacle part)
  pair (plus a ``fcl.distance`` call per pair when ``margin > 0``), no bounding-volume prefilter,
  no early exit; the FCL objects are built once per plan and only their transforms are set;
* motion: with ``settings.motion_resolution`` (not None) a candidate also needs the postures
  between q and it, at most that far apart (k - 1 evenly spaced, k = ceil(dq / resolution)), to
  be collision-free, each checked the same plain way;
* selection: the collision-free candidate with the smallest D, ties broken by candidate order;
* stop: D <= eps (REACHED); ``max_steps`` postures beyond the start (BUDGET_SPENT; when
  max_steps is None, ``settings.step_budget(D0, rate)`` with rate the sum over the terms of the
  weight times the lever: a reach's envelope radius, a gaze's 1); a local minimum (no free
  candidate, or the selected posture, rounded to 1e-9 rad, already lies on the trajectory) ends
  plain SOO (NO_PATH);
* step escalation: at a local minimum the step becomes ``min(dq * factor, cap)`` (cap: twice
  the base step unless given) unless it is already at the cap (then NO_PATH); at most
  ``settings.max_interventions`` escalations per plan (then BUDGET_SPENT); the base step comes back as soon as the
  trajectory gets below the best distance it had at the minimum.

Start checks as in the paper's planner: a start outside the joint limits or in collision is
INVALID_START; a reach target outside the envelope of the active joints (the sum of the distances
between successive active joint origins on the effector's chain and the effector, around the
first of them) by more than eps / weight is OUT_OF_REACH. (The planner's second test of reach,
inverse kinematics after a failed plan, is not repeated here: compare plans whose targets are
within reach.)
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from kinematics.model import ArticulatedModel, Box
from kinematics.planning.contracts import DEFAULT_SETTINGS, Gaze, PlannerSettings, PlanStatus, Reach
from kinematics.scene import Scene


@dataclass(frozen=True)
class Escalation:
    """Step escalation, the reference's only intervention.

    factor : the step grows by this factor per local minimum (> 1)
    max_step : the cap [rad]; None for twice the base step
    """

    factor: float = 1.25
    max_step: float | None = None


@dataclass(frozen=True, eq=False)
class ReferenceResult:
    """A reference plan.

    status : PlanStatus
    path : (M, n) float, the postures, the start first [rad]
    distances : (M,) float, D along the path
    n_steps : M - 1
    n_candidates : candidate postures collision-checked (every in-limit candidate of every step)
    n_rejected : of those, how many were in collision or had a motion in collision
    n_deflected : steps at which the candidate of smallest D was in collision, or its motion was
        (a collision check changed the choice)
    n_motion_checks : postures between a candidate and q collision-checked
    n_motion_blocked : candidates free themselves but with a posture in collision on the way
    n_fcl_calls : FCL calls made
    n_interventions : escalations used
    seconds : wall time
    """

    status: PlanStatus
    path: np.ndarray
    distances: np.ndarray
    n_steps: int
    n_candidates: int
    n_rejected: int
    n_deflected: int
    n_motion_checks: int
    n_motion_blocked: int
    n_fcl_calls: int
    n_interventions: int
    seconds: float


def posture_key(q: np.ndarray) -> tuple:
    """A posture's identity on the trajectory: q rounded to 1e-9 rad."""
    return tuple(int(v) for v in np.round(np.asarray(q, dtype=float) * 1e9))


class PlainCollision:
    """Every (shape, obstacle part) pair through FCL, one call each; FCL objects built once."""

    def __init__(self, scene: Scene, model: ArticulatedModel, *, self_collision: bool = False,
                 margin: float = 0.0) -> None:
        self.margin = float(margin)
        self.shapes = list(model.body.shapes)
        self.objects = []
        self.local = []
        for s in self.shapes:
            self.objects.append(fcl.CollisionObject(_geometry(s), fcl.Transform()))
            self.local.append(_local_pose(s))
        self.parts = [obj for o in scene.obstacles for obj in o.fcl_objects()]
        self.pairs = [(a, b) for a in range(len(self.shapes)) for b in range(len(self.parts))]
        self.self_pairs = []
        if self_collision:
            adjacent = model.body.adjacent
            for i, a in enumerate(self.shapes):
                for k in range(i + 1, len(self.shapes)):
                    b = self.shapes[k]
                    if a.part != b.part and frozenset((a.part, b.part)) not in adjacent:
                        self.self_pairs.append((i, k))
        self.calls = 0

    def _hit(self, a, b) -> bool:
        self.calls += 1
        touching = fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
        if self.margin == 0.0:
            return touching
        self.calls += 1
        return fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()) < self.margin or touching

    def in_collision(self, T: np.ndarray) -> bool:
        """Whether the posture with frames T (n+1, 4, 4) collides; asks every pair."""
        for s, obj, L in zip(self.shapes, self.objects, self.local, strict=True):
            W = T[s.frame] @ L
            obj.setTransform(fcl.Transform(W[:3, :3], W[:3, 3]))
        hits = [self._hit(self.objects[a], self.parts[b]) for a, b in self.pairs]
        hits += [self._hit(self.objects[i], self.objects[k]) for i, k in self.self_pairs]
        return any(hits)


def _local_pose(shape) -> np.ndarray:
    """Pose of the FCL geometry in the shape's frame: a box about its centre, a capsule along
    its own z through the mid-point of its segment."""
    L = np.eye(4)
    if isinstance(shape, Box):
        L[:3, 3] = shape.center
        return L
    axis = np.asarray(shape.p1, float) - np.asarray(shape.p0, float)
    L[:3, 3] = (np.asarray(shape.p0, float) + np.asarray(shape.p1, float)) / 2
    length = np.linalg.norm(axis)
    if length > 0:
        z = axis / length
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(z, helper)
        x /= np.linalg.norm(x)
        L[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return L


def _geometry(shape):
    if isinstance(shape, Box):
        return fcl.Box(*(2.0 * np.asarray(shape.half_extents, float)))
    length = float(np.linalg.norm(np.asarray(shape.p1) - np.asarray(shape.p0)))
    if length == 0.0:
        return fcl.Sphere(float(shape.radius))
    return fcl.Capsule(float(shape.radius), length)


def objective(model: ArticulatedModel, terms: Sequence, T: np.ndarray) -> np.ndarray:
    """D of each frame set T (K, n+1, 4, 4): sum of weight * (distance [m] or angle [rad]); (K,)."""
    D = np.zeros(len(T))
    for t in terms:
        e = model.effector(t.effector)
        F = T[:, e.frame]
        point = np.einsum("kij,j->ki", F[:, :3, :3], np.asarray(e.offset, float)) + F[:, :3, 3]
        if isinstance(t, Reach):
            error = np.linalg.norm(point - np.asarray(t.target, float), axis=1)
        elif isinstance(t, Gaze):
            sight = np.einsum("kij,j->ki", F[:, :3, :3], np.asarray(e.direction, float))
            to = np.asarray(t.target, float) - point
            error = np.arctan2(np.linalg.norm(np.cross(sight, to), axis=1), np.sum(sight * to, axis=1))
        else:
            raise TypeError(f"expected Reach or Gaze terms, got {t!r}")
        D = D + t.weight * error
    return D


def _between(q: np.ndarray, joint: int, delta: float, resolution: float | None) -> np.ndarray:
    """The postures between q and q with ``joint`` moved by ``delta``, no more than ``resolution``
    apart (k - 1 evenly spaced, k = ceil(|delta| / resolution)); (k - 1, n), empty for None."""
    if resolution is None or abs(delta) <= resolution:
        return np.zeros((0, len(q)))
    k = math.ceil(abs(delta) / resolution - 1e-9)
    out = []
    for i in range(1, k):
        c = q.copy()
        c[joint] = q[joint] + delta * i / k
        out.append(c)
    return np.array(out).reshape(-1, len(q))


def _envelopes(model: ArticulatedModel, terms, active, q: np.ndarray) -> list:
    """(term, centre, radius) of each reach term; radius None when a prismatic joint moves it."""
    tree = model.tree
    T = tree.fk(q[None])[0]
    out = []
    for t in terms:
        if not isinstance(t, Reach):
            continue
        e = model.effector(t.effector)
        chain, j = [], e.frame - 1          # frame f belongs to joint f - 1; walk to the base
        while j >= 0:
            chain.append(j)
            j = int(tree.parents[j])
        moving = sorted(j for j in chain if j in set(active))
        tip = T[e.frame, :3, :3] @ np.asarray(e.offset, float) + T[e.frame, :3, 3]
        if not moving:
            centre, radius = tip, 0.0
        elif any(tree.joints[j].kind == "prismatic" for j in moving):
            centre, radius = tip, None       # no bound on the envelope
        else:
            points = [T[j + 1, :3, 3] for j in moving] + [tip]
            centre = points[0]
            radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(points[:-1], points[1:], strict=True))
        out.append((t, centre, radius))
    return out


def _unreachable(model: ArticulatedModel, terms, active, q: np.ndarray, eps: float) -> bool:
    """Whether some reach target lies outside its effector's envelope (by more than eps / w)."""
    return any(r is not None and t.weight * (np.linalg.norm(np.asarray(t.target, float) - c) - r) > eps
               for t, c, r in _envelopes(model, terms, active, q))


def _step_budget(model: ArticulatedModel, terms, active, q: np.ndarray, d0: float,
                 settings: PlannerSettings) -> int:
    """max_steps, or the budget scaled by D0 over the fastest descent per radian."""
    rate = sum(t.weight * (1.0 if r is None else r) for t, _, r in _envelopes(model, terms, active, q))
    rate += sum(t.weight for t in terms if not isinstance(t, Reach))
    return settings.step_budget(d0, rate)


def reference_plan(model: ArticulatedModel, scene: Scene, q_start: np.ndarray, terms: Sequence, *,
                   active: Sequence[int] | None = None, settings: PlannerSettings = DEFAULT_SETTINGS,
                   escalation: Escalation | None = None, self_collision: bool = False,
                   margin: float = 0.0) -> ReferenceResult:
    """Plan one trajectory the plain way (see the module docstring).

    Parameters
    ----------
    model : ArticulatedModel (its tree, body and effectors)
    scene : Scene, the obstacles
    q_start : (n,) float [rad]
    terms : sequence of Reach / Gaze
    active : joint indices to move (default all)
    settings : PlannerSettings (step, eps, max_steps, max_interventions, motion_resolution)
    escalation : Escalation, or None for plain SOO
    self_collision, margin : as for ``kinematics.scene.collision.CollisionChecker``

    Returns
    -------
    ReferenceResult
    """
    start = time.perf_counter()
    tree = model.tree
    n = tree.n
    terms = tuple(terms)
    active = sorted(range(n) if active is None else (int(j) for j in active))
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    checker = PlainCollision(scene, model, self_collision=self_collision, margin=margin)
    q = np.array(q_start, dtype=float)
    base = float(settings.step)
    dq = base
    eps = settings.eps
    resolution = getattr(settings, "motion_resolution", None)

    path = [q.copy()]
    distances = [float(objective(model, terms, tree.fk(q[None]))[0])]
    n_candidates = n_rejected = n_deflected = n_interventions = n_motion_checks = n_motion_blocked = 0

    def done(status: PlanStatus) -> ReferenceResult:
        return ReferenceResult(status=status, path=np.array(path), distances=np.array(distances),
                               n_steps=len(path) - 1, n_candidates=n_candidates, n_rejected=n_rejected,
                               n_deflected=n_deflected, n_motion_checks=n_motion_checks,
                               n_motion_blocked=n_motion_blocked, n_fcl_calls=checker.calls,
                               n_interventions=n_interventions,
                               seconds=time.perf_counter() - start)

    if not (np.all(q >= lo) and np.all(q <= hi)) or checker.in_collision(tree.fk(q[None])[0]):
        return done(PlanStatus.INVALID_START)
    if _unreachable(model, terms, active, q, eps):
        return done(PlanStatus.OUT_OF_REACH)
    max_steps = _step_budget(model, terms, active, q, distances[0], settings)

    visited = {posture_key(q)}
    best = distances[0]
    best_at_minimum = None          # set by an escalation: restore the base step below it
    while True:
        if distances[-1] <= eps:
            return done(PlanStatus.REACHED)
        if len(path) - 1 >= max_steps:
            return done(PlanStatus.BUDGET_SPENT)

        candidates, motions = [], []
        for j in active:
            for delta in (dq, -dq):
                c = q.copy()
                c[j] = q[j] + delta
                if np.all(c >= lo) and np.all(c <= hi):
                    candidates.append(c)
                    motions.append(_between(q, j, delta, resolution))
        selected = None
        if candidates:
            C = np.array(candidates)
            T = tree.fk(C)
            D = objective(model, terms, T)
            free = np.array([not checker.in_collision(T[k]) for k in range(len(C))])
            for k, Q in enumerate(motions):                 # the motion there must be free too
                if len(Q):
                    TQ = tree.fk(Q)
                    blocked = [checker.in_collision(TQ[i]) for i in range(len(Q))]
                    n_motion_checks += len(Q)
                    n_motion_blocked += bool(free[k] and any(blocked))
                    free[k] &= not any(blocked)
            n_candidates += len(C)
            n_rejected += int((~free).sum())
            n_deflected += not free[int(np.argmin(D))]
            if free.any():
                i = min(np.flatnonzero(free), key=lambda k: (D[k], k))
                selected = (C[i], float(D[i]))

        if selected is not None and posture_key(selected[0]) not in visited:
            q, d = selected
            path.append(q.copy())
            distances.append(d)
            visited.add(posture_key(q))
            if d < best:
                best = d
                if best_at_minimum is not None and d < best_at_minimum:
                    dq, best_at_minimum = base, None       # past the minimum: the base step again
            continue

        # A local minimum: nowhere free to go, or back onto the trajectory.
        if escalation is None:
            return done(PlanStatus.NO_PATH)
        if n_interventions >= settings.max_interventions:
            return done(PlanStatus.BUDGET_SPENT)
        cap = 2.0 * base if escalation.max_step is None else float(escalation.max_step)
        if dq >= cap * (1 - 1e-12):
            return done(PlanStatus.NO_PATH)
        dq = min(dq * escalation.factor, cap)
        n_interventions += 1
        best_at_minimum = best
