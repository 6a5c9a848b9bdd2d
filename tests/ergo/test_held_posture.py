"""The held posture (``ergo.held_posture``): a reached case is scored in the most comfortable
collision-free posture that does the task, whatever the planner's seed; the plan's path leads
there; its discomfort's load term is the statics' own moments; and the layout the guidelines
recommend is the one cedo ranks first."""

import dataclasses

import numpy as np
import pytest

import ergo.held_posture as hp
from ergo.evaluate import EvaluationSettings
from ergo.held_posture import (
    NEUTRAL_DEG,
    TWIST_JOINTS,
    covered_shapes,
    discomfort,
    displacement_spans,
    neutral_posture,
)
from ergo.separation import SUPPORT_POINTS, near_pairs
from ergo.statics import STATIC_JOINTS, joint_strength, joint_torques
from kinematics.planning import Reach
from kinematics.planning.objective import Objective
from kinematics.scene import CollisionChecker
from moo.report.breakdown import breakdown_html
from moo.study import build_scene, evaluate_case
from tests.moo import keyboard_study as kb


def _x(study, design):
    return study.space.canonical(study.space.encode(design))


def _far(label: str) -> dict:
    """The guideline keyboard pushed 25 cm away: typing at arm's length."""
    g = kb.guideline(label)
    return {**g, "desk_edge": g["desk_edge"] + 0.25, "keyboard_x": g["keyboard_x"] + 0.25}


def _high(label: str) -> dict:
    """The guideline keyboard raised 25 cm above the elbow."""
    return {**kb.guideline(label), "keys_z": kb.guideline(label)["keys_z"] + 0.25}


def _typing(label: str, design: dict, seed: int, **evaluation):
    study = kb.study(label)
    if evaluation:
        study = dataclasses.replace(study, evaluation=dataclasses.replace(study.evaluation, **evaluation))
    x = _x(study, design)
    case, score = evaluate_case(study, x, seed, 0, 0)
    return study, x, case, score


@pytest.mark.parametrize("label", ["F5", "M95"])
def test_the_held_posture_reaches_is_free_and_lays_the_palm_on_the_keys(label):
    study, x, case, score = _typing(label, kb.guideline(label), 1)
    assert score.status == "reached" and score.held_posture == "predicted", score
    # the planner reached the palm contact's approach (half the hand's breadth off the keys),
    # where its end does not yet do the task: no discomfort of its to compare
    assert score.planner_reached is True and score.planner_discomfort is None
    q = case.result.path[-1]
    assert np.array_equal(q, case.held.q)
    model = case.model
    T = model.fk(case.result.path)
    objective = Objective(model, [Reach("right_hand", case.target)])
    assert objective.distances(T[-1:])[0] <= study.planner.eps
    # the whole way there is collision-free, from the plan's start, in moves no larger than the
    # planner's step (or the planner's own moves, which its escape agents may make longer)
    checker = CollisionChecker(build_scene(study, study.space.decode(x)), model.body)
    assert not checker.check(T).in_collision.any()
    *_, plain, _ = _typing(label, kb.guideline(label), 1, predict_posture=False)
    assert np.array_equal(case.result.path[0], plain.result.path[0])
    longest = max(study.planner.step, np.abs(np.diff(plain.result.path, axis=0)).max())
    assert np.abs(np.diff(case.result.path, axis=0)).max() <= longest + 1e-12
    assert case.result.n_steps == len(case.result.path) - 1 == len(case.result.distances) - 1
    # the legs, which neither the task nor the start moved, stay
    legs = model.joints(["right_leg", "left_leg"])
    assert np.array_equal(q[list(legs)], case.result.path[0][list(legs)])


def test_the_held_posture_does_not_depend_on_the_planners_seed():
    held = [_typing("M95", kb.guideline("M95"), seed) for seed in (1, 2, 3)]
    qs = np.array([case.held.q for _, _, case, _ in held])
    assert all(score.held_posture == "predicted" for *_, score in held)
    assert np.abs(qs - qs[0]).max() < 1e-4              # IPOPT's tolerance, not the planner's step
    assert len({score.rula for *_, score in held}) == 1
    # and the way there starts where the plan starts, on a stream no planner seed moves: the
    # trajectory scored, and so every score, is the same whatever the seed
    paths = [case.result.path for _, _, case, _ in held]
    assert all(np.array_equal(paths[0], p) for p in paths)
    assert len({(score.fatigue, score.rula) for *_, score in held}) == 1


def test_the_same_case_twice_gives_the_same_held_posture_bitwise():
    _, _, a, _ = _typing("F5", kb.guideline("F5"), 2)
    _, _, b, _ = _typing("F5", kb.guideline("F5"), 2)
    assert np.array_equal(a.held.q, b.held.q) and np.array_equal(a.result.path, b.result.path)


def test_without_prediction_the_planners_end_is_scored():
    _, _, case, score = _typing("F5", kb.guideline("F5"), 1, predict_posture=False)
    assert case.held is None and score.held_posture is None and score.discomfort is None
    _, _, predicted, _ = _typing("F5", kb.guideline("F5"), 1)
    assert not np.array_equal(case.result.path[-1], predicted.result.path[-1])


@pytest.mark.parametrize("label", ["F5", "M95"])
def test_a_plan_that_stops_short_reaches_by_the_way_to_the_held_posture(label):
    # a planner given 3 steps runs out of budget short of the keyboard; the predicted posture and
    # the way found to it from the plan's start reach, and the breakdown says the planner did not
    planner = dataclasses.replace(kb.study(label).planner, max_steps=3)
    study = dataclasses.replace(kb.study(label), planner=planner)
    x = _x(study, kb.guideline(label))
    plain = dataclasses.replace(study, evaluation=dataclasses.replace(study.evaluation, predict_posture=False))
    _, short = evaluate_case(plain, x, 1, 0, 0)
    assert short.status == "budget_spent" and short.budget == "max_steps"
    case, score = evaluate_case(study, x, 1, 0, 0)
    assert score.status == "reached" and score.budget is None and score.held_posture == "predicted"
    assert score.planner_reached is False and score.planner_discomfort is None and score.rula is not None
    T = case.model.fk(case.result.path)
    assert Objective(case.model, [Reach("right_hand", case.target)]).distances(T[-1:])[0] <= study.planner.eps
    checker = CollisionChecker(build_scene(study, study.space.decode(x)), case.model.body)
    assert not checker.check(T).in_collision.any()
    assert "the planner stopped short, reached by the way to the predicted held posture" in \
        breakdown_html([score.as_dict()])
    # the planner that reaches on its own says so
    *_, reached = _typing(label, kb.guideline(label), 1)
    assert reached.planner_reached is True


def test_predict_posture_must_be_a_bool():
    with pytest.raises(Exception, match="predict_posture"):
        EvaluationSettings(predict_posture="yes")


def test_the_neutral_posture_is_rulas_best_band():
    m = kb.person("M50")
    q = neutral_posture(m)
    for name, deg in NEUTRAL_DEG.items():
        assert q[m.tree.index(name)] == pytest.approx(np.radians(deg))
    # RULA's lower arm scores 1 at 60-100 deg, its neck 1 at 0-10 deg of flexion (McAtamney &
    # Corlett 1993): the neutral posture lies inside both bands
    assert 60 <= NEUTRAL_DEG["right_elbow_flexion"] <= 100 and 0 < NEUTRAL_DEG["neck_flexion"] < 10
    assert np.all(q >= m.tree.qlim[:, 0]) and np.all(q <= m.tree.qlim[:, 1])


def test_the_discomforts_load_term_is_the_statics_moments_over_strength():
    """The casadi discomfort against numpy: displacement from neutral over range (the trunk's and
    neck's twist and side-bend over 20 deg), plus each static joint's moment
    (ergo.statics.joint_torques, the fatigue model's) over its strength."""
    m = kb.person("F50")
    rng = np.random.default_rng(3)
    active = m.joints(["spine", "right_arm"])
    lim = m.tree.qlim
    for _ in range(5):
        q = m.q_home.copy()
        q[list(active)] = rng.uniform(lim[list(active), 0], lim[list(active), 1])
        load = float(rng.uniform(0, 5))
        tq = joint_torques(m, q[None], load_kg=load, hand="right")
        strength = [joint_strength(j, m.anthropometry) for j in STATIC_JOINTS]
        s = np.array([st.resist_flexing_nm if ax >= 0 else st.resist_extending_nm
                      for st, ax in zip(strength, tq.axial[0], strict=True)])
        span = lim[list(active), 1] - lim[list(active), 0]
        twists = [i for i, j in enumerate(active) if m.tree.names[j] in TWIST_JOINTS]
        span[twists] = np.radians(20.0)
        assert np.array_equal(displacement_spans(m)[list(active)], span)
        expected = np.sum(((q - neutral_posture(m))[list(active)] / span) ** 2) + np.sum((tq.magnitude[0] / s) ** 2)
        assert discomfort(m, q, active, load_kg=load) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("label", ["F5", "M95"])
@pytest.mark.parametrize("worse", [_far, _high], ids=["at_arms_length", "25cm_above_the_elbow"])
def test_the_guideline_keyboard_ranks_first_on_every_seed(label, worse):
    """ANSI/HFES 100-2007 (sec. 6) and ISO 9241-5 (4.3): the keyboard at seated elbow height
    within forearm reach, against one at arm's length or 25 cm above the elbow."""
    for seed in range(1, 6):
        *_, good = _typing(label, kb.guideline(label), seed)
        *_, bad = _typing(label, worse(label), seed)
        assert good.status == bad.status == "reached"
        assert good.rula <= bad.rula, (seed, good.rula, bad.rula)
        assert good.fatigue < bad.fatigue, (seed, good.fatigue, bad.fatigue)


def test_the_breakdown_says_how_the_scored_posture_was_found():
    *_, score = _typing("M50", kb.guideline("M50"), 1)
    html = breakdown_html([score.as_dict()])
    assert "the planner reached the approach to the contact, the held posture lays the palm on it (discomfort" in html
    row = {**score.as_dict(), "planner_discomfort": 0.9}             # a grasp point the planner's end reached
    assert "held posture predicted (discomfort 0.9 \u2192" in breakdown_html([row])
    row = {**score.as_dict(), "held_posture": "way blocked"}
    assert "scored where the planner stopped: no way to a more comfortable one found" in breakdown_html([row])
    hostile = {**score.as_dict(), "held_posture": "<script>x</script>", "discomfort": "NaN"}
    assert "<script>" not in breakdown_html([hostile]) and "held posture" not in breakdown_html([hostile])


def test_the_hands_middle_capsule_needs_no_plane_of_its_own():
    # the posture problem holds the radial and ulnar capsules apart; the middle one lies in their
    # hull in every posture (its ends are the averages of theirs), so any plane that holds both
    # off an obstacle holds it off too
    m = kb.person("M95")
    shapes = m.body.shapes
    covered = covered_shapes(shapes)
    assert sorted(shapes[k].name for k in covered) == ["left_hand", "right_hand"]
    rng = np.random.default_rng(2)
    Q = rng.uniform(m.tree.qlim[:, 0], m.tree.qlim[:, 1], (20, m.tree.n))
    T = m.fk(Q)
    ends = {s.name: [T[:, s.frame, :3, :3] @ p + T[:, s.frame, :3, 3] for p in (s.p0, s.p1)] for s in shapes}
    for e in (0, 1):
        middle = (ends["right_hand_radial"][e] + ends["right_hand_ulnar"][e]) / 2
        assert np.abs(middle - ends["right_hand"][e]).max() < 1e-12


def _keys_problem(label: str):
    """The typing case's model, checker, reach term and task joints, and its answer's near pairs."""
    study, x, case, score = _typing(label, kb.guideline(label), 1)
    checker = CollisionChecker(build_scene(study, study.space.decode(x)), case.model.body)
    terms = [Reach("right_hand", case.target)]
    active = tuple(sorted(case.active))
    shapes = hp._problem(case.model, terms, active, "right_hand").shapes
    pairs = near_pairs(checker, case.model.fk(case.held.q[None]), shapes, hp.PLANE_RANGE_M)
    return study, case, checker, terms, active, pairs


def test_a_box_is_held_apart_by_its_8_corners_not_padded_to_16():
    # IPOPT's time grows with the problem's rows: the keyboard, desk and chair are boxes, so
    # their problem has 8 support points a slot; the answer is the one of the 16-point problem
    # that repeats a corner 8 times (a repeated row holds nothing more)
    study, case, checker, terms, active, pairs = _keys_problem("F5")
    assert pairs.items and max(len(item[4]) for item in pairs.items) == 8
    small = hp._problem(case.model, terms, active, "right_hand", pairs)
    assert small.n_points == 8 and SUPPORT_POINTS == 16
    big = hp._Problem(case.model, (("reach", "right_hand"),), active, "right_hand", small.n_slots, SUPPORT_POINTS)
    start = case.result.path[0].copy()
    start[list(active)] = hp.neutral_posture(case.model)[list(active)]
    answers = []
    for problem in (small, big):
        convex, planes = problem.slots(pairs)
        answers.append(problem.solve(start, planes, problem.parameters(start, terms, study.planner.eps, 0.0, convex)))
    assert answers[0] is not None and answers[1] is not None
    assert np.abs(answers[0] - answers[1]).max() < 1e-4          # IPOPT's tolerance [rad]


def test_the_parts_round_the_target_are_held_apart_from_the_arm_in_the_first_solve():
    # the shapes paired with the parts round a reach target before an answer goes there: those
    # no joint moves without moving the hand (hand, forearm, upper arm and the trunk's), not
    # the head or the other arm
    _, case, checker, terms, active, _ = _keys_problem("M95")
    problem = hp._problem(case.model, terms, active, "right_hand")
    (target, chain), = hp._target_shapes(case.model, problem, terms)
    names = {case.model.body.shapes[s].name for s in chain}
    assert np.array_equal(target, case.target)
    assert {"right_hand_radial", "right_hand_ulnar", "right_forearm", "right_upper_arm"} <= names
    assert not any(n.startswith(("left_", "head")) for n in names) and "right_hand" not in names
    rest = case.result.path[0]
    plain = near_pairs(checker, case.model.fk(rest[None]), problem.shapes, hp.PLANE_RANGE_M)
    round_target = near_pairs(checker, case.model.fk(rest[None]), problem.shapes, hp.PLANE_RANGE_M,
                              hp._target_shapes(case.model, problem, terms))
    owner = [checker.obstacles[i].name for i in checker.part_owner]
    added = round_target.pairs - plain.pairs
    assert added and plain.pairs < round_target.pairs and {s for s, _ in added} <= set(chain)
    assert {(case.model.body.shapes[s].name, owner[o]) for s, o, *_ in round_target.items} >= {
        ("right_forearm", "keyboard"), ("right_hand_ulnar", "keyboard"), ("right_upper_arm", "desk_top")}
