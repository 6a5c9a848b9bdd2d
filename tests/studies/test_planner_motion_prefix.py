"""The compiled scan of an agent's postures (kinematics.planning.prefix_kernels) against the
plain check of every posture (``tests/kinematics/plain_reference.free_motion_prefix``): the same prefix and the
same count of checks, on segments that leave the limits, collide, or are blocked on the way."""

from __future__ import annotations

from collections import Counter

import numpy as np

from kinematics.planning import PlannerSettings, Reach
from kinematics.planning.contracts import PlanningProblem
from kinematics.planning.soo import _Search
from kinematics.scene import CollisionChecker
from moo.study import plan_design
from studies.maintenance import STUDY
from tests.kinematics.plain_reference import free_motion_prefix


def _search(res: float | None = 0.02):
    space = STUDY.space
    x = space.xl + np.random.default_rng(5).random(len(space)) * (space.xu - space.xl)
    scene, cases = plan_design(STUDY, x, 3, members=["M50"], tasks=["reach_filter"])
    case = cases[0]
    checker = CollisionChecker(scene, case.model.body)
    problem = PlanningProblem(model=case.model, q_start=case.result.path[0], terms=(Reach("right_hand", case.target),),
                              active=case.active)
    s = _Search(problem, checker, PlannerSettings(motion_resolution=res), np.random.default_rng(0))
    return s, case


def test_the_compiled_scan_stops_where_checking_every_posture_does():
    seen: Counter = Counter()
    for res in (0.02, None):
        s, case = _search(res)
        rng = np.random.default_rng(1)
        act = np.asarray(case.active)
        path = case.result.path
        for trial in range(150):
            start = path[rng.integers(len(path))]
            Q = np.repeat(start[None], int(rng.integers(1, 12)), axis=0)
            Q[:, act] += np.cumsum(rng.normal(0.0, (0.03, 0.3)[trial % 2], (len(Q), len(act))), axis=0)
            if trial % 10 == 0:
                Q[rng.integers(len(Q)), act[0]] = 9.0           # outside the limits
            if trial % 3 == 0:      # free postures of the plan far apart: the way between may be blocked
                Q = path[rng.integers(len(path), size=int(rng.integers(1, 4)))]
            s.n_checks = 0
            n = s.free_motion_prefix(Q, start)
            fast = s.n_checks
            s.n_checks = 0
            assert n == free_motion_prefix(s, Q, start) and fast == s.n_checks
            ok = s.free(Q)
            first_bad = len(Q) if ok.all() else int(np.argmin(ok))
            seen["whole" if n == len(Q) else "on the way" if n < first_bad else "at a posture"] += 1
    assert seen["whole"] > 10 and seen["at a posture"] > 10 and seen["on the way"] > 3
