"""Accessibility as the paper defines it: the number N of distinct trajectory solutions, and
how far a solution keeps from the scene.

"The larger the number of solutions, the easier the component can be accessed." A case is
planned from K start postures (``moo.attempts``); the successful plans are then grouped:

* **distinct**: two successful trajectories are the same solution when their effector paths,
  each resampled to :data:`RESAMPLE_POINTS` points evenly spaced by arc length, stay within
  ``tolerance`` [m] of each other point by point (the largest of the point-to-point
  distances, a parametrised Hausdorff bound). Solutions are grouped greedily in attempt order:
  each path joins the first earlier representative it is within tolerance of, else it starts
  a new group; N is the number of groups (0..K). Paths from different starts begin apart, so
  a start perturbed more than ``tolerance`` in effector space already makes a new solution:
  N counts the distinct ways in, including from where.
* **clearance**: the smallest FCL distance between the body and the scene's obstacles over a
  trajectory's postures (:func:`path_clearance`), 0 when a posture touches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from kinematics.errors import check_finite_array, fail
from kinematics.model import ArticulatedModel
from kinematics.scene import CollisionChecker

RESAMPLE_POINTS = 32          # points per effector path when comparing two solutions
CLEARANCE_POSTURES = 20       # at most this many postures per path go to FCL's distance queries (speed)


def resample_by_arc_length(path: np.ndarray, n: int = RESAMPLE_POINTS) -> np.ndarray:
    """(n, 3) points evenly spaced by arc length along a polyline (M, 3) [m]; a path that does
    not move (or has one point) gives its first point n times."""
    path = check_finite_array("effector path", path, (None, 3))
    if len(path) == 0:
        raise fail("effector path", path, "expected at least one point")
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0.0:
        return np.repeat(path[:1], n, axis=0)
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, path[:, k]) for k in range(3)], axis=1)


def path_gap(a: np.ndarray, b: np.ndarray, n: int = RESAMPLE_POINTS) -> float:
    """The largest point-to-point distance [m] between two effector paths resampled by arc length."""
    return float(np.linalg.norm(resample_by_arc_length(a, n) - resample_by_arc_length(b, n), axis=1).max())


def distinct_solutions(paths: Sequence[np.ndarray], tolerance: float) -> list[int]:
    """Group successful effector paths into distinct solutions (module docstring).

    Parameters
    ----------
    paths : effector paths (M_i, 3) [m] of the successful attempts, in attempt order
    tolerance : [m] >= 0, paths within it of a representative at every resampled point are
        the same solution

    Returns
    -------
    list of int, the group of each path (0, 1, ...); N = ``max + 1`` (0 for no path)
    """
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise fail("distinct_tolerance", tolerance, "expected a finite distance >= 0 [m]")
    representatives: list[np.ndarray] = []
    groups = []
    for p in paths:
        r = resample_by_arc_length(p)
        for g, rep in enumerate(representatives):
            if np.linalg.norm(r - rep, axis=1).max() <= tolerance:
                groups.append(g)
                break
        else:
            groups.append(len(representatives))
            representatives.append(r)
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
