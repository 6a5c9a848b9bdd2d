"""The shared workstation study (cedo's main job): its scene, one evaluation, and each objective
telling two designs of the study apart in the direction an ergonomist expects."""

import numpy as np
import pytest

from moo.cli import DEFAULT_STUDY
from moo.report.noise import nudged
from moo.study import evaluate_design, plan_design
from moo.view.design import DesignSession
from studies.workstation import DESK_FRONT, STUDY, shared_desk

PEOPLE = ("F5", "F50", "M50", "M95")
TASKS = ("type", "take_mouse", "see_screen")


def centre(**changes) -> dict:
    return dict(STUDY.space.decode(STUDY.space.centre()), **changes)


def evaluate(**changes):
    return evaluate_design(STUDY, centre(**changes), 1)


def test_cedo_run_runs_the_shared_workstation():
    assert DEFAULT_STUDY == STUDY.name == "workstation"


@pytest.mark.parametrize("corner", ["xl", "xu"])
def test_the_scene_builds_at_the_corners_of_the_design_space(corner):
    design = STUDY.space.decode(getattr(STUDY.space, corner))
    scene = shared_desk(design)
    assert {o.name for o in scene.obstacles} >= {"desk_top", "keyboard", "mouse", "screen", "screen_stand"}
    assert set(scene.targets) == {"keys", "mouse", "screen_centre"}
    assert scene.obstacle("desk_top").aabb[1][2] == pytest.approx(design["desk_height"])
    keyboard = scene.obstacle("keyboard").aabb
    keys = scene.target("keys")             # where the palm rests: on the keyboard's top
    assert keys.position[2] == pytest.approx(keyboard[1][2]) and keyboard[0][0] < keys.position[0] < keyboard[1][0]
    assert keys.contact.touch == "palm" and keys.contact.normal.tolist() == [0.0, 0.0, 1.0]
    assert scene.target("mouse").position[0] == pytest.approx(DESK_FRONT + design["mouse_x"])
    assert scene.target("screen_centre").position[2] == pytest.approx(
        design["desk_height"] + design["screen_height"], abs=0.01)


def test_the_centre_design_is_evaluated_for_four_people_and_three_tasks():
    r = evaluate()
    cases = r.evaluation.cases
    assert [(c.label, c.task) for c in cases] == [(p, t) for p in PEOPLE for t in TASKS]
    assert all(np.isfinite(list(r.objectives.values())))
    assert 0 <= r.objectives["accessibility"] <= len(cases) * STUDY.evaluation.accessibility_attempts
    assert 0.0 < r.objectives["visibility"] < 1.0
    assert all(1 <= c.rula <= 7 and 0 <= c.fatigue <= 1 for c in cases)


def test_accessibility_falls_when_the_mouse_is_beyond_the_small_womans_reach():
    """The mouse at the desk's far right corner (0.95 m ahead, 0.5 m right of the hips) is out
    of the 5th-percentile woman's reach, not out of the 95th-percentile man's."""
    near = evaluate(mouse_x=0.08, mouse_y=-0.25)
    far = evaluate(mouse_x=0.40, mouse_y=-0.50)
    assert far.objectives["accessibility"] < near.objectives["accessibility"]
    mouse = {c.label: c.reached for c in far.evaluation.cases if c.task == "take_mouse"}
    assert not mouse["F5"] and mouse["M95"]


def test_visibility_prefers_a_screen_below_eye_level_to_one_above_it():
    """The small woman's eyes are 1.05 m up, the tall man's 1.29 m: a screen centre 0.45 m over
    a 0.72 m desk (1.17 m) lies above her eyes; at 0.18 m (0.90 m) it lies below everyone's,
    in the zone ISO 9241-5 asks for."""
    low = evaluate(screen_height=0.18, screen_distance=0.30)
    high = evaluate(screen_height=0.45, screen_distance=0.30)
    assert low.objectives["visibility"] > high.objectives["visibility"] + 0.05


def test_rula_is_worse_at_a_desk_too_high_for_the_small_woman():
    """At 0.85 m the keys are 0.30 m above her hand at rest (0.59 m): her shoulder lifts to
    them; at 0.62 m her upper arm can hang."""
    low = evaluate(desk_height=0.62, keyboard_x=0.12, mouse_x=0.08)
    high = evaluate(desk_height=0.85, keyboard_x=0.12, mouse_x=0.08)
    assert high.objectives["rula"] > low.objectives["rula"]


def test_fatigue_grows_when_the_keyboard_is_pushed_back():
    """Keys 0.25 m behind the desk's edge hold the arm out in front for ten minutes; at 0.10 m
    the forearm stays near the body, and the shoulder's torque is smaller."""
    def typing(keyboard_x):
        r = evaluate(keyboard_x=keyboard_x)
        return r.objectives["fatigue"], {c.label: c.fatigue for c in r.evaluation.cases
                                         if c.task == "type" and c.reached}
    near, near_cases = typing(0.10)
    far, far_cases = typing(0.25)
    assert set(near_cases) == set(far_cases) == set(PEOPLE)
    assert all(far_cases[p] > near_cases[p] for p in PEOPLE)
    assert far > near


def _same_result(mine, theirs) -> None:
    assert np.array_equal(mine.x, theirs.x) and np.array_equal(mine.F, theirs.F) and np.array_equal(mine.G, theirs.G)
    assert [c.as_dict() for c in mine.evaluation.cases] == [c.as_dict() for c in theirs.evaluation.cases]


def test_cedo_design_shows_evaluate_designs_scores_for_the_main_job_move_after_move():
    """The live session of the main job on two workers (each keeping the study and the design's
    scene across the cases it plans): the breakdown ``evaluate_design`` gives, here in this
    process, for every design shown; a design moved away from and back to scores the same."""
    with DesignSession(STUDY, workers=2) as session:
        first = session.wait(timeout=600)
        _same_result(first.result, evaluate_design(STUDY, STUDY.space.centre(), 1))
        for changes in ({"desk_height": 0.70}, {"mouse_x": 0.30, "mouse_y": -0.40}, {"desk_height": 0.725}):
            session.set_values(changes)
            shown = session.wait(timeout=600)
            _same_result(shown.result, evaluate_design(STUDY, session.values, 1))
        session.set_values({"desk_height": 0.70})
        again = session.wait(timeout=600)
        session.set_values({"desk_height": 0.725})
        back = session.wait(timeout=600)
        _same_result(back.result, shown.result)
        assert back.request > shown.request and again.values["desk_height"] == 0.70


# A workstation design (bench.robustness's sample, --sample-seed 1, its 8th) where the F5's typing
# counted a second way in: the probe took the detours of a plan from a perturbed start for
# another way, while the way scored had its detours cut. The attempts' ways are now
# compared with their detours cut, as the way scored is (kinematics.planning.motion.shortcut):
# one way in, on every planner seed and 1 mm away (it was N = 2 on the seeds, and 1 or 2 under
# nudges in the other cases: all 5 cases with N = 2 in two samples of 12 designs; now none has N = 2).
TWO_WAYS = np.array([0.8049, 0.2645, 0.3255, -0.4329, 0.5308, 0.2317, 2.0388])


def _workstation_n(x: np.ndarray, seed: int) -> int:
    _, (case,) = plan_design(STUDY, x, seed, members=["F5"], tasks=["type"])
    return case.n_solutions


def test_n_is_the_designs_not_the_seeds_or_a_millimetre():
    # attempt 0 is the way to the held posture, the others draw from a stream no seed or design
    # moves (moo.study.ATTEMPT_STREAM): the same N on every seed, and on the design 1 mm away
    x = STUDY.space.canonical(TWO_WAYS)
    assert [_workstation_n(x, s) for s in (1, 2, 3)] == [1, 1, 1]
    rng = np.random.default_rng(5)
    assert [_workstation_n(nudged(STUDY, x, rng), 1) for _ in range(2)] == [1, 1]
