"""From plans to the four objectives and the breakdown a designer reads."""

import dataclasses
import json
import math

import numpy as np
import pytest

from ergo import rula
from ergo.evaluate import (
    OBJECTIVES,
    UNREACHED,
    Case,
    CaseScore,
    Evaluation,
    EvaluationSettings,
    _last,
    _last_scores,
    _rula_input,
    accommodated,
    aggregate,
    evaluate,
    score_case,
)
from ergo.objectives import NAMES, spec
from ergo.posture import mannequin_posture
from kinematics import InputError, planar_robot
from kinematics.model import Anthropometry, Side, mannequin
from kinematics.planning import Gaze, PlannerSettings, Reach, plan
from kinematics.scene import CollisionChecker, Scene

M50 = mannequin(Anthropometry(1.755, 84.6, "male"), label="M50")
ACTIVE = M50.joints(["spine", "neck", "right_arm"])


def shelf_scene(z=0.9):
    pose = np.eye(4)
    pose[:3, 3] = (0.75, -0.2, z)
    return Scene().add_box("shelf", (0.4, 0.6, 0.05), pose=pose)


def reach_case(target, scene, *, load_kg=0.0, hold_s=0.0, gaze=True, label="M50"):
    terms = [Reach("right_hand", target)] + ([Gaze(target, weight=0.05)] if gaze else [])
    r = plan(M50, CollisionChecker(scene, M50.body), M50.q_home, terms, active=ACTIVE,
             settings=PlannerSettings(step=0.04, eps=0.02))
    return Case(label, "reach", M50, r, "right_hand", target, ACTIVE,
                gaze_target=target if gaze else None, load_kg=load_kg, hold_s=hold_s)


def test_a_reached_case_is_scored_and_explained():
    target = np.array([0.45, -0.25, 1.15])
    scene = shelf_scene()
    c = score_case(reach_case(target, scene, load_kg=2.0, hold_s=30.0), scene)
    assert c.reached and c.status == "reached" and c.visible is True
    assert 1 <= c.rula <= 7 and c.rula_worst >= c.rula and c.rula_action_level in (1, 2, 3, 4)
    assert c.rula_driver in ("upper_arm", "lower_arm", "wrist", "wrist_twist", "neck", "trunk", "legs")
    assert 0.0 < c.fatigue < 1.0 and c.fatigue_joint == "right_shoulder"
    assert c.reach_margin > 0 and c.gaze_angle_deg < 35
    json.dumps(c.as_dict())          # the breakdown goes to the archive as JSON


def test_heavier_and_longer_is_more_fatiguing_and_static_load_raises_rula():
    target = np.array([0.45, -0.25, 1.15])
    scene = shelf_scene()
    light = score_case(reach_case(target, scene, load_kg=0.5, hold_s=10.0, gaze=False), scene)
    heavy = score_case(reach_case(target, scene, load_kg=5.0, hold_s=120.0, gaze=False), scene)
    assert heavy.fatigue > light.fatigue
    assert heavy.rula >= light.rula
    assert light.visible is None and light.gaze_angle_deg is None


def test_a_hidden_target_is_not_visible():
    target = np.array([0.45, -0.25, 1.15])
    scene = shelf_scene()
    seen = reach_case(target, scene)
    eye = M50.effector("eyes").position(M50.fk(seen.result.path[-1]))[0]
    pose = np.eye(4)
    pose[:3, 3] = eye + 0.6 * (target - eye)          # a small plate on the final line of sight
    scene.add_box("visor", (0.01, 0.06, 0.06), pose=pose)
    c = score_case(reach_case(target, scene), scene)
    assert c.reached and c.visible is False and c.gaze_angle_deg < 35


def test_an_unreached_case_counts_against_accessibility():
    scene = shelf_scene()
    far = score_case(reach_case(np.array([1.6, -0.25, 1.15]), scene), scene)
    near = score_case(reach_case(np.array([0.45, -0.25, 1.15]), scene), scene)
    assert far.status == "out_of_reach" and not far.reached and far.reach_margin < 0
    e = aggregate([near, far])
    assert e.accessibility == 1.0 and e.visibility == near.visibility
    # Posture and fatigue over the reached case only; the unreached one stays in the breakdown.
    assert e.rula == near.rula and e.fatigue == near.fatigue and e.cases == (near, far)
    assert aggregate([near, far], "worst").rula == near.rula
    assert set(e.objectives()) == {"accessibility", "accommodation", "visibility", "rula", "fatigue"}
    assert e.accommodation == 0.0          # M50 missed one of two tasks: not accommodated


def scored(rula_score, fatigue, reached, label="P"):
    """A CaseScore as score_case returns it, with the fields the aggregate reads set."""
    return CaseScore(label=label, task="t", status="reached" if reached else "out_of_reach", reached=reached,
                     distance=0.0 if reached else 0.3, n_steps=10, interventions=(), reach_margin=0.1,
                     rula=rula_score, rula_worst=rula_score, rula_action_level=1, rula_arm="right",
                     rula_driver="upper_arm", rula_load_driven=False, fatigue=fatigue, fatigue_joint="right_shoulder",
                     exhausted=(), visible=None, visible_fraction=None, gaze_angle_deg=None)


def test_rula_and_fatigue_are_over_the_reached_cases():
    # Two reached (3, 0.2) and (5, 0.4); two that gave up in easy postures (1, 0.01): they would
    # pull the mean down to 2.5 / 0.155 if they counted.
    cases = [scored(3, 0.2, True), scored(1, 0.01, False), scored(5, 0.4, True), scored(1, 0.01, False)]
    e = aggregate(cases)
    assert e.accessibility == 2.0
    assert e.rula == pytest.approx(4.0) and e.fatigue == pytest.approx(0.3)
    worst = aggregate(cases, "worst")
    assert worst.rula == 5.0 and worst.fatigue == pytest.approx(0.4)
    assert aggregate(cases[:2]).rula == 3.0                     # one reached case: its own score


def test_accommodation_is_the_share_of_people_with_every_task_reached():
    # Two people, two tasks each, two cases reached in both designs: accessibility cannot tell
    # them apart, accommodation can. A: P reached both, Q neither; B: each reached one.
    a = aggregate([scored(3, 0.2, True, "P"), scored(3, 0.2, True, "P"),
                   scored(1, 0.0, False, "Q"), scored(1, 0.0, False, "Q")])
    b = aggregate([scored(3, 0.2, True, "P"), scored(1, 0.0, False, "P"),
                   scored(1, 0.0, False, "Q"), scored(3, 0.2, True, "Q")])
    assert a.accessibility == b.accessibility == 2.0
    assert a.accommodation == 0.5 and b.accommodation == 0.0
    assert accommodated(a.cases) == (1, 2) and accommodated(b.cases) == (0, 2)
    everyone = aggregate([scored(3, 0.2, True, label) for label in ("P", "Q", "R")])
    assert everyone.accommodation == 1.0 and everyone.objectives(["accommodation"]) == {"accommodation": 1.0}
    assert (spec("accommodation").low, spec("accommodation").high, spec("accommodation").maximised) == (0.0, 1.0, True)


def test_visibility_is_over_the_reached_cases_with_something_to_see():
    # what the eyes saw on a way that did not get there is the planner's wandering: a case that
    # gave up where the screen filled the view (1.0) does not lift the design's visibility
    def seen(share, reached):
        return dataclasses.replace(scored(3, 0.2, reached), visibility=share)

    assert aggregate([seen(0.4, True), seen(1.0, False), seen(0.6, True)]).visibility == pytest.approx(0.5)
    assert aggregate([seen(0.4, True), scored(3, 0.2, True)]).visibility == 0.4      # nothing to see: left out
    assert aggregate([seen(1.0, False), scored(3, 0.2, True)]).visibility == UNREACHED["visibility"] == 0.0
    assert math.isnan(aggregate([scored(3, 0.2, True), scored(1, 0.0, False)]).visibility)


@pytest.mark.parametrize("how", ["mean", "worst"])
def test_a_design_where_nobody_reaches_has_the_worst_posture(how):
    # Nobody reached, in relaxed postures: its RULA and fatigue are the worst of their ranges
    # (7 and 1), never NaN, and worse than any design where someone reached.
    nobody = aggregate([scored(1, 0.0, False), scored(2, 0.05, False)], how)
    assert nobody.accessibility == 0.0
    assert (nobody.rula, nobody.fatigue) == (UNREACHED["rula"], UNREACHED["fatigue"]) == (7.0, 1.0)
    assert (spec("rula").high, spec("fatigue").high) == (7.0, 1.0)
    someone = aggregate([scored(6, 0.9, True), scored(1, 0.0, False)], how)
    assert someone.rula < nobody.rula and someone.fatigue < nobody.fatigue


def test_the_planar_rrr_is_scored_as_a_sagittal_arm_watched_from_a_fixed_eye():
    rob = planar_robot((0.2, 0.1, 0.2))
    goal = np.array([-0.25, 0.30, 0.0])
    r = plan(rob, CollisionChecker(Scene(), rob.body), np.radians([10, 20, 20]), [Reach("tip", goal)],
             settings=PlannerSettings(step=0.08, eps=0.02))
    case = Case("RRR(20,10,20)", "reach", rob, r, "tip", goal, (0, 1, 2), hold_s=10.0)
    watched = evaluate([case], Scene(), EvaluationSettings(rrr_eye=(0.0, -0.5, 0.0)))
    assert watched.accessibility == 1.0 and watched.cases[0].visibility_held == 1.0
    # graded: along the motion the tip swings out beyond the optimum eye rotation (15 deg)
    assert 0.5 < watched.cases[0].visibility_motion < watched.visibility < 1.0
    wall = Scene().add_prism("wall", [[-0.4, -0.2], [0.4, -0.2], [0.4, -0.15], [-0.4, -0.15]], z=(-0.05, 0.05))
    hidden = score_case(case, wall, EvaluationSettings(rrr_eye=(0.0, -0.5, 0.0)))
    assert hidden.visible is False
    unwatched = evaluate([case], Scene())
    assert math.isnan(unwatched.visibility) and unwatched.cases[0].visible is None
    assert 0 < unwatched.fatigue < 1 and unwatched.rula >= 1


def test_bad_input():
    with pytest.raises(InputError, match="aggregate"):
        EvaluationSettings(aggregate="median")
    with pytest.raises(InputError, match="step_time_s"):
        EvaluationSettings(step_time_s=0.0)
    with pytest.raises(InputError, match="cases"):
        aggregate([])
    target = np.array([0.45, -0.25, 1.15])
    case = reach_case(target, shelf_scene())
    with pytest.raises(InputError, match="load_kg"):
        Case("M50", "reach", M50, case.result, "right_hand", target, ACTIVE, load_kg=-1.0)
    with pytest.raises(InputError, match="target"):
        Case("M50", "reach", M50, case.result, "right_hand", [np.nan, 0, 0], ACTIVE)


def test_an_evaluation_holds_every_registered_objective():
    # The names come from the one registry, ergo.objectives; Evaluation has one field for each.
    assert OBJECTIVES == NAMES
    fields = [f for f in Evaluation.__dataclass_fields__ if f != "cases"]
    assert fields == list(NAMES)


@pytest.mark.parametrize(("load_kg", "hold_s"), [(0.0, 0.0), (3.0, 90.0)])
def test_final_rula_sliced_from_the_trajectory_equals_scoring_the_final_posture(load_kg, hold_s):
    man = mannequin(Anthropometry(1.62, 60.0, "female"))
    rng = np.random.default_rng(5)
    lo, hi = man.tree.qlim[:, 0], man.tree.qlim[:, 1]
    s = EvaluationSettings()
    for _ in range(5):
        path = np.clip(man.q_home + rng.normal(0.0, 0.5, (12, man.tree.n)), lo, hi)
        posture = mannequin_posture(man, path)
        whole = rula.score(_rula_input(posture, s, Side.RIGHT, load_kg, hold_s))
        plain = rula.score(_rula_input(_last(posture), s, Side.RIGHT, load_kg, hold_s))
        sliced = _last_scores(rula.score_fields(_rula_input(posture, s, Side.RIGHT, load_kg, hold_s)))
        for k in plain.__dataclass_fields__:
            assert np.array_equal(getattr(sliced, k), getattr(plain, k)), k
            assert np.array_equal(getattr(sliced, k)[..., 0], getattr(whole, k)[..., -1]), k
        assert rula.worst_frame(sliced) == rula.worst_frame(plain)


@pytest.mark.parametrize(("load_kg", "hold_s", "side"), [(0.0, 0.0, Side.RIGHT), (3.0, 90.0, Side.LEFT),
                                                         (12.0, 5.0, Side.RIGHT)])
def test_the_cases_unchecked_rula_input_is_the_checked_one(load_kg, hold_s, side):
    """score_case builds its RulaInput without the constructor's checks and copies; the checked
    constructor given the same items (its defaults for the rest) holds the same arrays and
    scores every frame the same."""
    man = mannequin(Anthropometry(1.62, 60.0, "female"))
    rng = np.random.default_rng(11)
    lo, hi = man.tree.qlim[:, 0], man.tree.qlim[:, 1]
    path = np.clip(man.q_home + rng.normal(0.0, 0.6, (40, man.tree.n)), lo, hi)
    built = _rula_input(mannequin_posture(man, path), EvaluationSettings(), side, load_kg, hold_s)
    given = {k: getattr(built, k) for k in rula.RulaInput.__dataclass_fields__
             if k not in ("arm_supported", "body_muscle_use", "body_load_kg", "body_load_mode")}
    given["arm_load_mode"] = str(built.arm_load_mode[0, 0])
    checked = rula.RulaInput(**given)
    for k in rula.RulaInput.__dataclass_fields__:
        a, b = getattr(built, k), getattr(checked, k)
        assert a.shape == b.shape and a.dtype.kind == b.dtype.kind and np.array_equal(a, b), k
    got, want = rula.score(built), rula.score(checked)
    for k in want.__dataclass_fields__:
        assert np.array_equal(getattr(got, k), getattr(want, k)), k
    assert len(set(want.score_c.ravel().tolist())) > 1              # frames that score differently
