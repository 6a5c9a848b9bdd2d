"""Accessibility from K attempts per case (moo.attempts): K = 1 is the single plan, N counts
distinct successful trajectories, reproducibly."""

import dataclasses

import numpy as np
import pytest

from ergo.evaluate import Case, EvaluationSettings, score_case
from kinematics import InputError, planar_robot
from kinematics.planning import PlannerSettings, Reach, plan
from kinematics.scene import CollisionChecker, Scene
from moo.attempts import seeded_start
from moo.definition import changed_parts, fingerprint
from moo.report import breakdown_html
from moo.search.archive import ARCHIVE, Archive
from moo.search.run import run_study
from moo.study import build_scene, case_rng, evaluate_design

from .small_study import BEHIND_POST, STUDY

X = np.array([0.30, 0.25])      # the part ahead of the arm, clear of the post
BESIDE = np.array([-0.15, 0.05])    # near the base, past the post's end


def _with(attempts: int, **kw) -> object:
    return dataclasses.replace(STUDY, evaluation=EvaluationSettings(accessibility_attempts=attempts, **kw))


MEASURED = _with(1, clearance=True)     # the single plan, its clearance measured


def _plain_score(x: np.ndarray, seed: int) -> dict:
    """The single plan made by hand (home posture, the case's Generator), scored without attempts."""
    scene = build_scene(STUDY, STUDY.space.decode(x))
    robot, task = STUDY.members[0], STUDY.tasks[0]
    target = scene.target("part").position
    checker = CollisionChecker(scene, robot.body)
    result = plan(robot, checker, robot.q_home, [Reach("tip", target)], active=(0, 1, 2), settings=STUDY.planner,
                  policy=STUDY.make_policy(), rng=case_rng(seed, STUDY.space.canonical(x), 0, 0))
    case = Case(label=robot.label, task=task.name, model=robot, result=result, effector="tip", target=target,
                active=(0, 1, 2), hold_s=task.hold_s)
    return score_case(case, scene, MEASURED.evaluation).as_dict()


@pytest.mark.parametrize("x", [X, np.array([-0.30, 0.30])])     # ahead, and behind the post
def test_one_attempt_is_the_single_plan_bit_for_bit(x):
    r = evaluate_design(MEASURED, x, seed=3)
    by_hand = _plain_score(x, 3)
    assert r.evaluation.cases[0].as_dict() == by_hand
    assert r.evaluation.accessibility == float(by_hand["reached"])
    assert by_hand["n_solutions"] == int(by_hand["reached"])
    assert by_hand["clearance_m"] > 0.0
    # by default the clearance is not measured (FCL distances cost as much as the plan)
    assert evaluate_design(STUDY, x, seed=3).evaluation.cases[0].clearance_m is None


def test_attempts_count_distinct_solutions_reproducibly():
    one = evaluate_design(STUDY, X, seed=3).evaluation.cases[0]
    four = evaluate_design(_with(4), X, seed=3)
    case = four.evaluation.cases[0]
    assert case.reached and 1 <= case.n_solutions <= 4
    assert four.evaluation.accessibility == case.n_solutions == four.evaluation.mean_solutions
    # the case is scored on attempt 0: the same figures as with one attempt
    assert dataclasses.replace(case, n_solutions=one.n_solutions) == one
    again = evaluate_design(_with(4), X, seed=3)
    assert np.array_equal(again.F, four.F) and again.evaluation.cases == four.evaluation.cases


@pytest.mark.parametrize("x, planner", [([0.45, 0.55], STUDY.planner),         # 0.71 m away: out of reach
                                        (X, PlannerSettings(step=0.08, max_steps=3, max_interventions=0))])
def test_a_case_attempt_0_does_not_reach_has_no_solution(x, planner):
    study = dataclasses.replace(_with(4), planner=planner)
    one = evaluate_design(dataclasses.replace(STUDY, planner=planner), x, seed=3).evaluation.cases[0]
    four = evaluate_design(study, x, seed=3).evaluation.cases[0]
    assert not one.reached and four.n_solutions == 0
    assert dataclasses.replace(four, n_solutions=None) == dataclasses.replace(one, n_solutions=None)


def _n(x: np.ndarray, seed: int) -> int:
    return evaluate_design(_with(4, start_spread_rad=1.0), x, seed=seed).evaluation.cases[0].n_solutions


def test_perturbed_starts_find_more_than_one_way_in_only_where_the_scene_offers_one():
    # near the base, past the post's end, the arm can fold either way around the post
    assert max(_n(BESIDE, s) for s in (1, 2, 3)) >= 2
    # ahead of the post there is one way in, however far apart the starts are
    assert [_n(X, s) for s in (1, 2, 3)] == [1, 1, 1]


@pytest.mark.parametrize("field, value", [("accessibility_attempts", 0), ("accessibility_attempts", 1.5),
                                          ("start_spread_rad", 0.0)])
def test_bad_settings_are_refused_by_name(field, value):
    with pytest.raises(InputError, match=field):
        EvaluationSettings(**{field: value})


def test_the_setting_is_part_of_the_fingerprint():
    assert changed_parts(fingerprint(STUDY), _with(3)) == ["evaluation"]
    assert changed_parts(fingerprint(STUDY), _with(1)) == []
    assert changed_parts(fingerprint(STUDY), MEASURED) == []        # clearance changes no objective


def test_the_breakdown_reports_n_clearance_and_the_share_who_reach():
    four = evaluate_design(_with(4, clearance=True, start_spread_rad=1.0), BESIDE, seed=1).evaluation
    cases = [c.as_dict() for c in four.cases]
    n = cases[0]["n_solutions"]
    assert n >= 2
    html = breakdown_html(cases + [{**cases[0], "label": "other", "reached": False, "n_solutions": 0}])
    assert f"{n} distinct solution" in html and f"clearance {cases[0]['clearance_m']:.3f} m" in html
    assert "People who reach every task of theirs: 1 of 2 (50%)" in html
    assert f"mean N (distinct solutions) over the cases: {n / 2:.2f}" in html
    assert four.as_dict()["mean_solutions"] == n


def test_attempt_settings_change_the_fingerprint_only_when_they_matter():
    recorded = fingerprint(STUDY)
    assert changed_parts(recorded, _with(1, start_spread_rad=0.5)) == []      # no effect with K = 1
    assert changed_parts(fingerprint(_with(3)), _with(3, start_spread_rad=0.5)) == ["evaluation"]


def test_a_start_is_free_within_limits_or_none():
    robot = planar_robot((0.2, 0.2, 0.25), qlim=(-0.2, 0.2))
    free = CollisionChecker(Scene(), robot.body)
    for seed in range(5):
        q = seeded_start(robot, free, (1, 2), 1.0, np.random.default_rng(seed))
        assert q[0] == robot.q_home[0] and np.all(np.abs(q) <= 0.2)     # only active joints move
    walled = CollisionChecker(Scene().add_sphere("ball", 0.3, (0.0, 0.0, 0.0)), robot.body)
    assert seeded_start(robot, walled, (0, 1, 2), 0.3, np.random.default_rng(0)) is None


def test_the_same_front_and_every_n_with_one_worker_or_two(tmp_path):
    study = dataclasses.replace(_with(3, start_spread_rad=1.0), space=BEHIND_POST.space)   # where ways in differ
    runs = []
    for n_jobs in (1, 2):
        out = tmp_path / f"jobs{n_jobs}"
        run_study(study, seed=4, pop_size=4, n_gen=2, n_jobs=n_jobs, out=out)
        with Archive(out / ARCHIVE) as a:
            by_design = {tuple(r["x"]): [c["n_solutions"] for c in r["breakdown"]] for r in a.evaluations()}
        runs.append(((out / "front.csv").read_text(), by_design))
    assert runs[0] == runs[1]
    assert max(n for ns in runs[0][1].values() for n in ns) >= 2        # the run did count several ways in
