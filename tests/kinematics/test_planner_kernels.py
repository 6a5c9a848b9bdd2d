"""The planner's fused step kernels against the plain pieces they replace."""

from __future__ import annotations

import numpy as np
import trimesh

from kinematics.model import Anthropometry, mannequin
from kinematics.planning import Gaze, Reach
from kinematics.planning.kernels import (
    candidate_buffers,
    candidate_distances,
    moved_frames,
    screen_in_order,
    screen_motion,
)
from kinematics.planning.objective import Objective
from kinematics.scene import CollisionChecker, Scene
from kinematics.scene.collision_kernels import PROVEN_HIT


def bay() -> Scene:
    """Boxes, a cylinder, a sphere and a torus mesh in front of a mannequin at the origin."""
    s = Scene("bay")
    s.add_box("table", (0.6, 1.2, 0.04), _at(0.6, -0.1, 0.80))
    s.add_box("shelf", (0.35, 0.7, 0.03), _at(0.55, -0.2, 1.35))
    s.add_cylinder("post", 0.04, 0.6, _at(0.7, 0.2, 1.1))
    s.add_sphere("knob", 0.05, (0.4, 0.05, 1.2))
    s.add_mesh("ring", trimesh.creation.torus(0.12, 0.025), _at(0.45, -0.3, 1.1))
    return s


def _at(x: float, y: float, z: float) -> np.ndarray:
    P = np.eye(4)
    P[:3, 3] = x, y, z
    return P


def _setup():
    man = mannequin(Anthropometry(1.755, 84.6, "male"))
    tree = man.tree
    obj = Objective(man, [Reach("right_hand", [0.6, -0.35, 0.95]), Gaze([0.5, 0.0, 1.0])])
    need = obj.arrays.need
    n = tree.n
    joints = np.repeat(np.arange(n), 2)
    return man, tree, obj, need, joints


def test_candidate_distances_equal_the_objective_on_the_full_candidate_fk():
    man, tree, obj, need, joints = _setup()
    n = tree.n
    rng = np.random.default_rng(0)
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    dropped = 0
    for _ in range(20):
        q = np.clip(man.q_home + rng.normal(0.0, 0.3, n), lo, hi)
        j = rng.integers(n)
        q[j] = hi[j]                                        # a joint at its limit: one candidate drops
        dq = rng.uniform(0.005, 0.5)
        deltas = np.tile([dq, -dq], n)
        T0 = tree.fk(q)[0]
        buf = candidate_buffers(n)
        keep, D = buf.keep, buf.D
        count = candidate_distances(T0, q, joints, deltas, tree.arrays, obj.arrays, buf)
        moved = q[joints] + deltas
        inside = np.flatnonzero((moved >= lo[joints]) & (moved <= hi[joints]))
        dropped += 2 * n - len(inside)
        assert np.array_equal(keep[:count], inside)
        plain = obj.distances(tree.fk_candidates(T0, q, joints[inside], deltas[inside]))
        assert np.array_equal(D[:count], plain)             # bitwise
    assert dropped > 0


def test_screen_in_order_stops_where_the_batched_screening_does():
    man, tree, obj, need, joints = _setup()
    n = tree.n
    checker = CollisionChecker(bay(), man.body)
    rng = np.random.default_rng(1)
    Tout = np.empty((1, n + 1, 4, 4))
    seen = set()
    for _ in range(60):
        q = np.clip(man.q_home + rng.normal(0.0, 0.6, n), tree.qlim[:, 0], tree.qlim[:, 1])
        deltas = np.tile([0.2, -0.2], n)
        T0 = tree.fk(q)[0]
        order = rng.permutation(2 * n).astype(np.int64)
        start = int(rng.integers(0, 4))
        pos, verdict = screen_in_order(T0, q, joints, deltas, order, start, tree.arrays, Tout, checker.screen_arrays)
        Tc = tree.fk_candidates(T0, q, joints, deltas)
        plain = checker._screen_many(Tc, order[start:], stop=True)
        if pos == len(order):
            assert verdict == PROVEN_HIT and np.all(plain == PROVEN_HIT)
            seen.add("all")
            continue
        assert pos - start + 1 == len(plain) and verdict == plain[-1]
        assert np.array_equal(Tout[0], Tc[order[pos]])       # bitwise the candidate FK
        seen.add("free" if verdict == 0 else "fcl")
        seen.add("hit first" if pos > start else "first")
    assert {"free", "hit first"} <= seen


def test_screen_motion_stops_at_the_first_posture_on_the_way_not_proven_free():
    man, tree, obj, need, joints = _setup()
    n = tree.n
    checker = CollisionChecker(bay(), man.body)
    rng = np.random.default_rng(4)
    Tm = np.empty((1, n + 1, 4, 4))
    seen = set()
    for _ in range(60):
        q = np.clip(man.q_home + rng.normal(0.0, 0.5, n), tree.qlim[:, 0], tree.qlim[:, 1])
        T0 = tree.fk(q)[0]
        joint = int(rng.integers(n))
        between = rng.uniform(-0.6, 0.6) * np.arange(1, 6) / 6
        i, v = screen_motion(T0, q, joint, between, 0, tree.arrays, Tm, checker.screen_arrays)
        Tc = tree.fk_candidates(T0, q, np.full(len(between), joint), between)
        plain = checker._screen_many(Tc, np.arange(len(between), dtype=np.int64), stop=False)
        not_free = np.flatnonzero(plain != 0)
        if len(not_free) == 0:
            assert (i, v) == (len(between), 0)
            seen.add("free")
        else:
            assert (i, v) == (not_free[0], plain[not_free[0]]) and np.array_equal(Tm[0], Tc[i])
            seen.add("stopped")
    assert seen == {"free", "stopped"}


def test_moved_frames_are_bitwise_those_of_the_candidate_fk():
    man, tree, _, _, _ = _setup()
    rng = np.random.default_rng(2)
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    out = np.empty((1, tree.n + 1, 4, 4))
    for _ in range(20):
        q = np.clip(man.q_home + rng.normal(0.0, 0.3, tree.n), lo, hi)
        T0 = tree.fk(q)[0]
        j, delta = int(rng.integers(tree.n)), float(rng.uniform(-0.5, 0.5))
        moved_frames(T0, q, j, delta, tree.arrays, out)
        assert np.array_equal(out[0], tree.fk_candidates(T0, q, np.array([j]), np.array([delta]))[0])
