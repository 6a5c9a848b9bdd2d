"""What the benchmarks against OMPL share: RRT-Connect in a joint subspace on cedo's collision
checker, the independent validation of a path, and the figures of a comparison.

Used by ``bench/vs_ompl.py`` (random RRR scenes) and ``bench/vs_ompl_human.py`` (the 28-DOF
mannequin in the built-in studies). Needs OMPL's Python bindings (``pip install -e ".[bench]"``).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from kinematics.model import Body, KinematicTree
from kinematics.scene import CollisionChecker, Scene, reference_in_collision


def import_ompl(script: str, seed: int) -> tuple[ModuleType, ModuleType] | None:
    """OMPL's ``base`` and ``geometric`` modules, quiet and seeded; None (and a line on stderr)
    when the bindings are missing.

    OMPL seeds its generators once per process, before the first planner: a run over several
    benchmark seeds seeds OMPL with the first. RRT-Connect's result depends on the wall clock
    anyway (its time limit), so it is not bit-reproducible in any case.
    """
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:
        print(f"{script} needs OMPL's Python bindings: pip install 'ompl>=1.6' "
              f"(or pip install -e '.[bench]'); import failed with: {exc!r}", file=sys.stderr)
        return None
    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    ou.RNG.setSeed(int(seed))
    return ob, og


# --------------------------------------------------------------------------- RRT-Connect
@dataclass
class RRTRun:
    """One RRT-Connect run in the active joints.

    exact : an exact solution was found (the path ends on a goal state)
    seconds : OMPL set-up + solve [s]
    setup : the set-up alone [s]
    status : OMPL's planner status, lower case ("exact_solution", "timeout", ...)
    path : (M, n) full joint vectors of the solution's states, or None
    interpolated : (M', n) the same after ``PathGeometric.interpolate()``, or None
    """

    exact: bool
    seconds: float
    setup: float
    status: str
    path: np.ndarray | None = None
    interpolated: np.ndarray | None = None


def rrt_connect(ob: ModuleType, og: ModuleType, tree: KinematicTree, checker: CollisionChecker,
                q_start: np.ndarray, active: Sequence[int], goals: np.ndarray, *, resolution: float,
                budget: float) -> RRTRun:
    """Plan with OMPL's RRT-Connect from ``q_start`` to any of ``goals`` in the ``active`` joints.

    The state space is a RealVectorStateSpace over the active joints, bounded by their joint
    limits (the SOO never wraps through a limit either); the other joints keep their values in
    ``q_start``. The validity checker calls ``checker.check`` on one posture, the collision
    checker the SOO uses. ``resolution`` is the longest motion segment OMPL leaves unchecked
    (L2 in the active joints) [rad]; ``goals`` (K, n) full joint vectors, collision-free, go
    into one ``GoalStates``. ``budget`` [s] covers the set-up and the solve.
    """
    t0 = time.perf_counter()
    act = np.asarray(active, dtype=np.intp)
    k = len(act)
    lim = tree.qlim[act]
    space = ob.RealVectorStateSpace(k)
    bounds = ob.RealVectorBounds(k)
    for j in range(k):
        bounds.setLow(j, float(lim[j, 0]))
        bounds.setHigh(j, float(lim[j, 1]))
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
    si = ob.SpaceInformation(space)
    q = np.array(q_start, dtype=float)[None].copy()

    def valid(state) -> bool:
        for i in range(k):
            q[0, act[i]] = state[i]
        return not checker.check(tree.fk(q)).in_collision[0]

    si.setStateValidityChecker(valid)
    si.setup()

    def state_of(vector: np.ndarray):
        s = si.allocState()
        for i in range(k):
            s[i] = float(vector[act[i]])
        return s

    goal = ob.GoalStates(si)
    for g in goals:
        goal.addState(state_of(g))
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(state_of(q_start))
    pdef.setGoal(goal)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    setup = time.perf_counter() - t0
    remaining = budget - setup
    status = planner.solve(remaining) if remaining > 0 else None
    exact = status is not None and pdef.hasExactSolution()
    seconds = time.perf_counter() - t0
    name = "timeout" if status is None else str(status.getStatus().name).lower()
    if not exact:
        return RRTRun(False, seconds, setup, name)

    def full(states) -> np.ndarray:
        out = np.repeat(np.asarray(q_start, dtype=float)[None], len(states), axis=0)
        out[:, act] = [[s[i] for i in range(k)] for s in states]
        return out

    p = pdef.getSolutionPath()
    path = full(p.getStates())
    dense = og.PathGeometric(p)          # outside the timed region: for the validation only
    dense.interpolate()
    return RRTRun(True, seconds, setup, name, path, full(dense.getStates()))


# --------------------------------------------------------------------------- validation
def densify(path: np.ndarray, step: float) -> np.ndarray:
    """The path with every segment split so that no joint moves more than ``step``; (M', n)."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        k = max(1, math.ceil(float(np.max(np.abs(b - a))) / step - 1e-9))
        out.append(a + (np.arange(1, k + 1)[:, None] / k) * (b - a))
    return np.concatenate(out)


def validate_path(scene: Scene, body: Body, tree: KinematicTree, path: np.ndarray, *, resolution: float | None,
                  effector_error: float, eps: float, interpolated: np.ndarray | None = None,
                  self_collision: bool = False) -> tuple[bool, str]:
    """Check a planner's path with python-fcl alone (``reference_in_collision``), not the planners'
    checker: within the joint limits, every posture free, the motions free (``interpolated``
    when given, else the path densified to ``resolution`` rad, infinity norm; None checks the
    postures only), and the final effector within ``eps`` (``effector_error`` [m], measured by
    the caller). Returns (ok, why not)."""
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    dense = interpolated if interpolated is not None else (
        path if resolution is None or len(path) < 2 else densify(path, resolution))
    if not np.all((dense >= lo - 1e-12) & (dense <= hi + 1e-12)):
        return False, "outside joint limits"
    if reference_in_collision(scene, body, tree.fk(path), self_collision=self_collision).any():
        return False, "a posture in collision"
    if reference_in_collision(scene, body, tree.fk(dense), self_collision=self_collision).any():
        return False, "a motion in collision"
    if not effector_error <= eps:
        return False, f"final effector {effector_error:.3f} m from the target > eps"
    return True, ""


# --------------------------------------------------------------------------- figures
def median(x: Sequence[float]) -> float | None:
    return round(statistics.median(x), 5) if len(x) else None


def comparison(soo: Sequence[tuple[bool, float]], rrt: Sequence[tuple[bool, float]]) -> dict:
    """The figures of one comparison: ``soo`` and ``rrt`` hold (solved, seconds) per case, in the
    same order. Medians are over the cases both solved; ``ratio_of_medians`` is the SOO's median
    over RRT-Connect's, ``median_ratio`` the median of the per-case ratios."""
    if len(soo) != len(rrt):
        raise ValueError("soo and rrt must hold one entry per case")
    both = [(a[1], b[1]) for a, b in zip(soo, rrt, strict=True) if a[0] and b[0]]
    m_soo, m_rrt = median([a for a, _ in both]), median([b for _, b in both])
    return {
        "n": len(soo),
        "soo_solved": sum(a[0] for a in soo),
        "rrt_solved": sum(b[0] for b in rrt),
        "both_solved": len(both),
        "only_soo": sum(a[0] and not b[0] for a, b in zip(soo, rrt, strict=True)),
        "only_rrt": sum(b[0] and not a[0] for a, b in zip(soo, rrt, strict=True)),
        "neither": sum(not a[0] and not b[0] for a, b in zip(soo, rrt, strict=True)),
        "soo_median_both_s": m_soo,
        "rrt_median_both_s": m_rrt,
        "ratio_of_medians": round(m_soo / m_rrt, 3) if m_soo is not None and m_rrt else None,
        "median_ratio": median([a / b for a, b in both if b > 0]),
    }


def comparison_table(rows: Sequence[tuple[str, dict]]) -> str:
    """A text table of ``comparison`` figures, one labelled row each."""
    head = (f"{'':10} {'n':>4} {'SOO':>5} {'RRT-C':>6} {'both':>5} {'only SOO':>9} {'only RRT':>9} "
            f"{'SOO med s':>10} {'RRT med s':>10} {'ratio':>7}")
    lines = [head, "-" * len(head)]
    for label, c in rows:
        def f(v) -> str:
            return "-" if v is None else f"{v:.4f}"

        def ratio(v) -> str:
            return "-" if v is None else f"{v:.2f}"
        lines.append(f"{label:10} {c['n']:>4} {c['soo_solved']:>5} {c['rrt_solved']:>6} {c['both_solved']:>5} "
                     f"{c['only_soo']:>9} {c['only_rrt']:>9} {f(c['soo_median_both_s']):>10} "
                     f"{f(c['rrt_median_both_s']):>10} {ratio(c['ratio_of_medians']):>7}")
    return "\n".join(lines)
