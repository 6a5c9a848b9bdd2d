"""Accessibility as the paper defines it: the number N of distinct trajectory solutions, and
how far a solution keeps from the scene.

"The larger the number of solutions, the easier the component can be accessed." A case is
planned from K start postures (``moo.attempts``); its successful trajectories are then grouped:

* **distinct**: two successful trajectories are the same solution when the hand could slide
  from one path to the other without passing through the scene: they take the same way in
  (over or under a bar, left or right of a post, through one opening or another). Tested by
  :func:`same_way`: both effector paths are resampled every :data:`PROBE_SPACING` by arc
  length and coupled as in their discrete Fréchet distance (Eiter & Mannila 1994, "Computing
  discrete Fréchet distance", TU Wien CD-TR 94/64: the monotone pairing of their points whose
  longest leash is least); every leash (the segment between two coupled points) is sampled
  every :data:`PROBE_SPACING`, and a sphere of :data:`PROBE_RADIUS` at each sample is checked
  against the scene by FCL (:func:`probe_checker`). All free: the same way. A leash from a
  point the probe cannot occupy (the hand passed within the probe's radius of a surface, as
  at a target on a panel) is not tested. Two starts a few degrees apart that then take the
  same way are one solution; two arm postures that bring the hand along the same way are one
  too (the test looks at the hand, not the arm). The deformation tried is one of many, so two
  paths it finds blocked may still be one way (N can overcount, never merge two ways that the
  scene separates at the sampled points). Trajectories are grouped greedily in attempt order:
  each joins the first earlier representative it is the same way as, else it starts a new
  group; N is the number of groups (0..K).
* **clearance**: the smallest FCL distance between the body and the scene's obstacles over a
  trajectory's postures (:func:`path_clearance`), 0 when a posture touches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from kinematics.errors import check_finite_array, fail
from kinematics.model import ArticulatedModel, Body, Capsule
from kinematics.scene import CollisionChecker, Scene

# The probe is a sphere well inside a hand (so a gap the hand went through is open to it): half
# the thinnest hand's half thickness (F1: 10.5 mm, kinematics.model.hand), so a leash between two
# paths that both hover over a surface the palm rests on is not blocked by that surface;
# samples 2 radii apart cover a leash, so an obstacle that crosses it meets a sphere.
PROBE_RADIUS = 0.005          # [m]
PROBE_SPACING = 2 * PROBE_RADIUS
MOST_POINTS = 200             # at most this many points per resampled path (a 2 m path is sampled every 1 cm)
CLEARANCE_POSTURES = 20       # at most this many postures per path go to FCL's distance queries (speed)


def resample_by_arc_length(path: np.ndarray, n: int) -> np.ndarray:
    """(n, 3) points evenly spaced by arc length along a polyline (M, 3) [m]; a path that does
    not move (or has one point) gives its first point n times."""
    path = check_finite_array("effector path", path, (None, 3))
    if len(path) == 0:
        raise fail("effector path", path, "expected at least one point")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if s[-1] <= 0.0:
        return np.repeat(path[:1], n, axis=0)
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, path[:, k]) for k in range(3)], axis=1)


def _resampled(path: np.ndarray) -> np.ndarray:
    """The path resampled every PROBE_SPACING (at most MOST_POINTS points, at least 2)."""
    length = float(np.linalg.norm(np.diff(np.asarray(path, dtype=float), axis=0), axis=1).sum())
    return resample_by_arc_length(path, min(MOST_POINTS, max(2, math.ceil(length / PROBE_SPACING) + 1)))


@njit(cache=True)
def _frechet_table(D: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    n, m = D.shape
    C = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            if i == 0 and j == 0:
                prev = 0.0
            elif i == 0:
                prev = C[0, j - 1]
            elif j == 0:
                prev = C[i - 1, 0]
            else:
                prev = min(C[i - 1, j], C[i, j - 1], C[i - 1, j - 1])
            C[i, j] = max(D[i, j], prev)
    return C


def frechet_coupling(A: np.ndarray, B: np.ndarray) -> tuple[float, np.ndarray]:
    """The discrete Fréchet distance between two polylines (n, d) and (m, d) and a coupling that
    realises it (Eiter & Mannila 1994): (L, 2) index pairs from (0, 0) to (n-1, m-1), each step
    advancing one or both; the largest Euclidean gap over the pairs is the distance."""
    C = _frechet_table(np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2))
    pairs, i, j = [(len(A) - 1, len(B) - 1)], len(A) - 1, len(B) - 1
    while i or j:          # walk back through the predecessor that gave each cell its value
        steps = [(a, b) for a, b in ((i - 1, j - 1), (i - 1, j), (i, j - 1)) if a >= 0 and b >= 0]
        i, j = min(steps, key=lambda ab: C[ab])
        pairs.append((i, j))
    return float(C[-1, -1]), np.array(pairs[::-1])


def probe_checker(scene: Scene) -> CollisionChecker:
    """A checker of the probe sphere (radius PROBE_RADIUS, in frame 0) against the scene."""
    return CollisionChecker(scene, Body((Capsule("probe", 0, np.zeros(3), np.zeros(3), PROBE_RADIUS),)))


def probe_free(probe: CollisionChecker, points: np.ndarray) -> np.ndarray:
    """(k,) bool: whether the probe sphere at each point (k, 3) [m] is clear of the scene."""
    T = np.repeat(np.eye(4)[None, None], len(points), axis=0)
    T[:, 0, :3, 3] = points
    return ~probe.check(T).in_collision


def same_way(P: np.ndarray, Q: np.ndarray, probe: CollisionChecker) -> bool:
    """Whether two effector paths (M, 3) [m] take the same way in (module docstring)."""
    A, B = _resampled(P), _resampled(Q)
    _, pairs = frechet_coupling(A, B)
    a, b = A[pairs[:, 0]], B[pairs[:, 1]]
    # each resampled point probed once (a point is coupled to several of the other path's)
    ends_free = probe_free(probe, A)[pairs[:, 0]] & probe_free(probe, B)[pairs[:, 1]]
    gap = np.linalg.norm(b - a, axis=1)
    samples = [a[k] + np.linspace(0.0, 1.0, math.ceil(gap[k] / PROBE_SPACING) + 1)[1:-1, None] * (b[k] - a[k])
               for k in np.flatnonzero(ends_free & (gap > PROBE_SPACING))]
    return not samples or bool(np.all(probe_free(probe, np.concatenate(samples))))


def distinct_solutions(paths: Sequence[np.ndarray], probe: CollisionChecker) -> list[int]:
    """Group successful trajectories into distinct solutions (module docstring).

    Parameters
    ----------
    paths : effector paths (M_i, 3) [m] of the successful attempts, in attempt order
    probe : the scene's :func:`probe_checker`

    Returns
    -------
    list of int, the group of each path (0, 1, ...); N = ``max + 1`` (0 for no path)
    """
    representatives: list[np.ndarray] = []
    groups = []
    for p in paths:
        for g, rep in enumerate(representatives):
            if same_way(rep, p, probe):
                groups.append(g)
                break
        else:
            groups.append(len(representatives))
            representatives.append(p)
    return groups


def clearance_postures(n_postures: int, at_most: int = CLEARANCE_POSTURES) -> np.ndarray:
    """Indices of the postures whose clearance is measured: all of a short path, else
    ``at_most`` evenly spaced ones, the first and the last always among them."""
    if n_postures <= at_most:
        return np.arange(n_postures)
    return np.unique(np.round(np.linspace(0, n_postures - 1, at_most)).astype(int))


def path_clearance(model: ArticulatedModel, checker: CollisionChecker, path: np.ndarray) -> float:
    """The trajectory's clearance [m]: the smallest FCL distance between the body and the scene
    over its postures (:func:`clearance_postures`: every posture up to 20, else 20 evenly spaced
    ones, so a minimum between two of them can be missed: 50 postures cost the office study 28 %
    more evaluation time, 20 cost 8 %), 0 when one touches; +inf with no obstacle. FCL reports
    a penetration as a negative distance (-1 for most shape pairs), also for a contact too
    shallow for the checker's verdict (seen on 1 case of 2880 in the workstation run): it
    counts as touching, 0."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    T = model.tree.fk(path[clearance_postures(len(path))])
    report = checker.check(T, distance=True)
    if np.any(report.in_collision):
        return 0.0
    return max(0.0, float(np.min(report.min_distance)))
