"""The compiled RRT-Connect run (kinematics.planning.connect_kernels) against the plain pieces and
the plain Python search (tests/kinematics/plain_reference.py): the same nearest nodes, the same
first blocked posture of a segment, the same count of checks, and, in whole plans, the same
statuses, interventions, checks and Generator state, and paths within PATH_TOL."""

from __future__ import annotations

import contextlib
import math
from unittest import mock

import numpy as np
import pytest

from kinematics import planar_robot
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import (
    ConnectEscape,
    CooperationPolicy,
    PlannerSettings,
    PlanStatus,
    Reach,
    default_policy,
    plan,
)
from kinematics.planning.connect_kernels import (
    FIRST_CHUNK,
    SegmentArrays,
    check_order,
    counted_checks,
    moved_frames,
    n_postures,
    nearest,
    scan_segment,
)
from kinematics.planning.contracts import DEFAULT_SETTINGS
from kinematics.planning.motion import interpolate
from kinematics.scene import CollisionChecker, Scene
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT
from tests.kinematics.plain_reference import PlainConnect, same_path
from tests.kinematics.test_planner_kernels import _at, bay

MAN = mannequin(Anthropometry(1.755, 84.6, "male"))
ACTIVE = MAN.joints(["spine", "neck", "right_arm"])
RRR = planar_robot((0.2, 0.1, 0.2))


def bug_trap() -> Scene:
    """A closed box with one slot around the target (tests/kinematics/test_connect.py's)."""
    s = Scene("bug trap")
    for name, (cx, cy), (sx, sy) in (("top", (0.33, 0.10), (0.22, 0.02)), ("bottom", (0.33, 0.0), (0.22, 0.02)),
                                     ("back", (0.45, 0.05), (0.02, 0.12)), ("front_up", (0.23, 0.095), (0.02, 0.03)),
                                     ("front_down", (0.23, 0.005), (0.02, 0.03))):
        s.add_box(name, (sx, sy, 0.1), pose=_at(cx, cy, 0.0))
    return s


def _plain_search(agent, state, res):
    """ConnectEscape's search in plain Python (each segment checked with ``PlannerState.free``)."""
    return PlainConnect(state, res)


# --------------------------------------------------------------------------- the pieces
@pytest.mark.parametrize("m", [1, 3, 7, 8, 9, 13, 16, 17, 28, 127, 128, 129, 300, 1000])
def test_nearest_is_a_node_at_the_least_squared_distance(m):
    """Within 1e-12 (relative) of numpy's least squared distance: the kernel is free to add the
    squares in its own order (ties and near-ties may then fall either way)."""
    rng = np.random.default_rng(m)
    Q = rng.normal(size=(60, m)) * 10.0 ** rng.uniform(-3, 3, size=(60, m))
    Q[40:50] = Q[10:20]                               # ties: the first of equal nodes wins
    Q[50:55, :8] = Q[0:5, :8]                         # equal first 8 terms (the pruning's bound), other tails
    for _ in range(20):
        x = rng.normal(size=m) if rng.random() < 0.5 else Q[rng.integers(60)] + 1e-9 * rng.normal(size=m)
        for n in (1, 37, 60):
            d2 = ((Q[:n] - x) ** 2).sum(axis=1)
            i = nearest(Q, n, x)
            assert 0 <= i < n and d2[i] <= d2.min() * (1 + 1e-12) + 1e-300


def test_scan_segment_finds_the_first_posture_the_checker_calls_not_free_and_counts_as_the_chunks():
    tree, act = MAN.tree, np.asarray(ACTIVE, dtype=np.int64)
    lo, hi = tree.qlim[:, 0].copy(), tree.qlim[:, 1].copy()
    rng = np.random.default_rng(3)
    q0 = 0.1 * rng.uniform(lo, hi)            # the joints that are not active are carried at these
    T = tree.fk(q0)
    moved, res, outcomes = moved_frames(tree.arrays, act, q0), 0.02, set()
    # a margin sends the pairs nearer than it to FCL: at 0, FCL judges only a 10 um band
    for trial, margin in ((t, m) for m in (0.0, 0.005) for t in range(60)):
        checker = CollisionChecker(bay(), MAN.body, margin=margin)
        a, b = rng.uniform(lo[act], hi[act]), rng.uniform(lo[act], hi[act])
        a = 0.3 * a
        if trial % 10 == 0:
            b[2] = hi[act[2]] + 0.3                   # leaves the joint limits on the way
        seg = interpolate(a, b, res)
        Q = np.repeat(q0[None], len(seg), axis=0)
        Q[:, act] = seg
        inside = tree.within_limits(Q)
        free = inside.copy()
        free[inside] = ~checker.check(tree.fk(Q[inside])).in_collision
        k = n_postures(a, b, res)
        assert k == len(seg)
        # in turn (an empty order) and coarse to fine: the first posture in that order not free
        for order in (np.zeros(0, dtype=np.int64), check_order(k)):
            ranks = order if len(order) else np.arange(k)
            first = int(np.argmin(free[ranks])) if not free.all() else len(seg)
            q, pos, pending, fcl = q0.copy(), 0, -1, 0
            seg_arrays = SegmentArrays(q, act, T, *moved)
            while True:
                pos, v = scan_segment(a, b, k, order, pos, pending, seg_arrays, tree.arrays, checker.screen_arrays)
                assert v != NON_FINITE
                if v == 0 or v == PROVEN_HIT:
                    break
                pending, fcl = int(checker.fcl_rows_collide(v)), fcl + 1
            assert pos == first, trial
            if tree.within_limits(q[None])[0]:           # (outside, the scan stops before its FK)
                assert np.array_equal(T, tree.fk(q)), trial   # the frames rebuilt are bitwise fk's
            outcomes.add((pos == k, fcl > 0))
            # the plain loop checks chunks of 8, 16, 32, ... (in the order) up to the one holding
            # the first blocked posture and counts those within the limits
            done, size, count = 0, FIRST_CHUNK, 0
            while done < len(seg):
                count += int(inside[ranks[done:done + size]].sum())
                if not free[ranks[done:done + size]].all():
                    break
                done, size = done + size, 2 * size
            assert counted_checks(a, b, k, order, pos, q, act, lo, hi) == count
    assert {True, False} <= {o[0] for o in outcomes}              # free and blocked segments
    assert any(o[1] for o in outcomes)                             # and some that needed FCL


@pytest.mark.parametrize("k", [1, 2, 3, 5, 8, 29, 30, 64, 100])
def test_check_order_is_a_permutation_from_the_end_coarse_to_fine(k):
    order = check_order(k)
    assert sorted(order.tolist()) == list(range(k)) and order[0] == k - 1
    if k >= 4:
        assert order[1] == (1 << ((k - 1).bit_length() - 1)) - 1       # then the largest power-of-two mark


# --------------------------------------------------------------------------- whole plans
def _same(model, checker, q0, goal, effector, policy, seed, active=None, settings=DEFAULT_SETTINGS):
    """Plan with the compiled agent and with the plain search; the same statuses, interventions,
    checks and draws, and paths within PATH_TOL."""
    runs = []
    for plain in (False, True):
        rng = np.random.default_rng(seed)
        with mock.patch.object(ConnectEscape, "_search", _plain_search) if plain else contextlib.nullcontext():
            r = plan(model, checker, q0, [Reach(effector, goal)], active=active, settings=settings, policy=policy(),
                     rng=rng)
        runs.append((r, rng.bit_generator.state))
    (a, sa), (b, sb) = runs
    assert a.status is b.status and a.budget == b.budget
    assert same_path(a.path, b.path)
    assert a.interventions == b.interventions
    assert a.n_collision_checks == b.n_collision_checks
    assert sa == sb                                    # the Generator moved on the same draws
    return a


def test_compiled_search_gives_the_plain_loops_plans_on_the_rrr():
    settings = PlannerSettings(step=0.05, eps=0.02)
    trap = CollisionChecker(bug_trap(), RRR.body)
    connect_only = lambda: CooperationPolicy([ConnectEscape()])        # noqa: E731 (a factory per plan)
    statuses = []
    for seed in range(5):
        r = _same(RRR, trap, np.array([math.pi / 2, 0.0, 0.0]), np.array([0.34, 0.05, 0.0]), "tip", default_policy,
                  seed, settings=settings)
        assert any(e.agent == "rrt_connect" for e in r.interventions)
        statuses.append(r.status)
        _same(RRR, trap, np.array([math.pi / 2, 0.0, 0.0]), np.array([0.34, 0.05, 0.0]), "tip", connect_only, seed,
              settings=settings)
    assert PlanStatus.REACHED in statuses
    # a search that spends its budget: the same failure, checks and draws
    small = lambda: CooperationPolicy([ConnectEscape(max_nodes=40)])   # noqa: E731 (a factory per plan)
    r = _same(RRR, trap, np.array([math.pi / 2, 0.0, 0.0]), np.array([0.34, 0.05, 0.0]), "tip", small, 0,
              settings=settings)
    assert r.status is PlanStatus.BUDGET_SPENT and r.budget == "max_nodes"


def test_compiled_search_gives_the_plain_loops_plans_on_the_mannequin():
    checker = CollisionChecker(bay(), MAN.body)
    connect_only = lambda: CooperationPolicy([ConnectEscape()])        # noqa: E731 (a factory per plan)
    q0 = np.zeros(MAN.tree.n)
    for goal, seed in (([0.45, -0.3, 1.1], 0), ([0.6, -0.3, 1.0], 0), ([0.45, -0.3, 1.1], 1)):
        r = _same(MAN, checker, q0, np.array(goal), "right_hand", connect_only, seed, active=ACTIVE)
        assert r.reached and r.interventions[0].agent == "rrt_connect"


def test_compiled_search_asks_fcl_for_what_the_screening_leaves():
    # Without the prefilter every pair whose boxes touch goes to FCL: the run stops at each such
    # posture, the checker's FCL answers, and the run goes on where it stopped.
    checker = CollisionChecker(bay(), MAN.body, prefilter=False)
    connect_only = lambda: CooperationPolicy([ConnectEscape()])        # noqa: E731 (a factory per plan)
    r = _same(MAN, checker, np.zeros(MAN.tree.n), np.array([0.45, -0.3, 1.1]), "right_hand", connect_only, 0,
              active=ACTIVE)
    assert r.reached
