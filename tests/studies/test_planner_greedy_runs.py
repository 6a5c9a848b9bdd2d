"""The compiled runs of greedy steps (kinematics.planning.greedy_kernels) against the plain step.

A plan whose greedy steps are taken in compiled runs must be the plan whose every step is taken
by the plain reference (``plain_reference.greedy_step``: full FK, numpy's sort, the checker's
``check``): the same statuses, interventions and counts of checks, the trajectory and D within
PATH_TOL. The
cases are the maintenance study's, whose bay (meshes, a pipe, a bracket, a panel) makes the
runs end in every way: local minima, steps handed over to FCL, tabu sets after backtracking.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from kinematics.planning import soo
from kinematics.planning.greedy_kernels import (
    RUN_HANDOVER,
    RUN_MINIMUM,
    RUN_STOPPED,
    _motion_far,
    shapes_moved,
)
from kinematics.scene import CollisionChecker, collision
from kinematics.scene.collision_kernels import NON_FINITE, PROVEN_HIT, screen, screen_moved
from moo.study import plan_design
from studies.maintenance import STUDY
from tests.kinematics.plain_reference import PATH_TOL, greedy_step, same_path

DESIGNS = 3


def _designs() -> np.ndarray:
    """Designs whose plans end every way, backtracking (a tabu set) included: seed 5 since the
    hand is flat (seed 4's plans no longer backtracked, as seed 7's stopped when the rest
    postures were derived)."""
    space = STUDY.space
    return space.xl + np.random.default_rng(5).random((DESIGNS, len(space))) * (space.xu - space.xl)


def _plain_descend(self, eps: float) -> int:
    """``_Search.descend`` by one plain step: a minimum, or the step made (as the planner's loop
    moves after a hand-over)."""
    chosen = greedy_step(self)
    if chosen is None or self.is_visited(chosen[0]):
        return RUN_MINIMUM
    self.move(*chosen)
    self.n_greedy += 1
    return RUN_STOPPED


def _plans(monkeypatch=None) -> list:
    if monkeypatch is not None:      # every step by the plain reference, one at a time
        monkeypatch.setattr(soo._Search, "descend", _plain_descend)
    out = []
    for x in _designs():
        _, cases = plan_design(STUDY, x, 3, members=["F5", "M95"])
        out += [c.result for c in cases]
    return out


def test_compiled_runs_plan_as_the_plain_step(monkeypatch):
    codes: Counter = Counter()
    tabu = Counter()
    descend = soo._Search.descend

    def counted(self, eps):
        code = descend(self, eps)
        codes[code] += 1
        tabu[len(self.ss.tabu) > 0] += 1
        return code

    monkeypatch.setattr(soo._Search, "descend", counted)
    compiled = _plans()
    monkeypatch.undo()
    python = _plans(monkeypatch)
    assert len(compiled) == len(python) == DESIGNS * 4
    for a, b in zip(compiled, python, strict=True):
        assert a.status is b.status and a.budget == b.budget
        assert same_path(a.path, b.path) and same_path(a.distances, b.distances, PATH_TOL)
        assert a.n_collision_checks == b.n_collision_checks
        assert [(e.agent, e.step, e.helped, e.detail) for e in a.interventions] == \
               [(e.agent, e.step, e.helped, e.detail) for e in b.interventions]
    # the runs ended in every way, with and without a tabu set
    assert {RUN_STOPPED, RUN_MINIMUM, RUN_HANDOVER} <= set(codes)
    assert tabu[True] and tabu[False]
    assert {r.status.name for r in compiled} >= {"REACHED", "NO_PATH"}


def _fcl_collides(checker: CollisionChecker, rows: int) -> bool:
    if rows == PROVEN_HIT:
        return True
    return rows > 0 and checker.fcl_rows_collide(rows)


def test_screen_moved_decides_as_screen_one_joint_from_a_free_posture(monkeypatch):
    # a 1 mm band (the checker's is 10 um) leaves many rows to FCL: "fewer rows" is exercised
    monkeypatch.setattr(collision, "PREFILTER_BAND", 1e-3)
    seen: Counter = Counter()
    for x in _designs():
        _screen_moves(x, seen)
    assert seen["hit"] and seen["free"] and seen["fewer rows"]


def _screen_moves(x: np.ndarray, seen: Counter) -> None:
    scene, cases = plan_design(STUDY, x, 3, members=["M95"], tasks=["reach_filter"])
    case = cases[0]
    man, tree = case.model, case.model.tree
    checker = CollisionChecker(scene, man.body)
    sc = checker.screen_arrays
    moved = shapes_moved(tree.arrays.moves, sc.shape_i)
    all_moved = np.ones(len(sc.shape_i), dtype=bool)
    rng = np.random.default_rng(len(seen))
    # free postures along the plan, each moved by one joint at a time
    for q in case.result.path[::3]:
        for a in case.active:
            for delta in (0.05, -0.05, 0.2, -0.2):
                qc = q.copy()
                qc[a] += delta * rng.uniform(0.5, 1.0)
                T = tree.fk(qc)
                full = screen(T, 0, sc)
                assert full != NON_FINITE
                full_hit = _fcl_collides(checker, full)
                part = screen_moved(T, 0, moved[a], sc)
                assert _fcl_collides(checker, part) == full_hit
                assert part in (0, PROVEN_HIT) or full == PROVEN_HIT or 0 < part <= full
                assert screen_moved(T, 0, all_moved, sc) == full      # every pair: screen's verdict
                seen["hit" if full_hit else "free"] += 1
                seen["fewer rows"] += full > 0 and part in range(full)


def test_a_motion_far_by_its_boxes_screens_free_at_every_posture_on_the_way():
    """_motion_far's certificate is sound: every posture between (here 24, denser than the
    planner's) screens free; and it holds often enough to matter, not on every move."""
    seen: Counter = Counter()
    for x in _designs():
        scene, cases = plan_design(STUDY, x, 3, members=["F5"])
        for case in cases:
            tree = case.model.tree
            sc = CollisionChecker(scene, case.model.body).screen_arrays
            moved = shapes_moved(tree.arrays.moves, sc.shape_i)
            S = len(sc.shape_i)
            lo, hi = np.empty((S, 3)), np.empty((S, 3))
            for q in case.result.path[::4]:
                T = tree.fk(q)[0]
                for a in case.active:
                    for delta in (0.1, -0.1):
                        qc = q.copy()
                        qc[a] += delta
                        Tc = tree.fk(qc)
                        far = _motion_far(T, Tc, moved[a], a, delta, tree.arrays.revolute[a], sc, lo, hi)
                        seen[far] += 1
                        if far:
                            between = np.repeat(q[None], 24, axis=0)
                            between[:, a] += delta * np.arange(1, 25) / 25
                            Tb = tree.fk(between)
                            assert all(screen_moved(Tb, k, moved[a], sc) == 0 for k in range(24))
    assert seen[True] > 100 and seen[False] > 100
