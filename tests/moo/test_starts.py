"""A free start in a study (``moo.starts``): the keyboard where the guidelines put it no longer
fails the case, a start moved out of collision is in the breakdown, a body through the desk is
``invalid_start`` naming the pair, a task's or study's start is used, bad starts are InputErrors,
and the same design gives the same start here and on two workers."""

import dataclasses
import math

import numpy as np
import pytest
from joblib.executor import get_memmapping_executor

from kinematics import InputError
from moo.definition import changed_parts, fingerprint
from moo.report.breakdown import breakdown_html
from moo.study import evaluate_case, evaluate_design
from tests.moo import keyboard_study as kb


def _x(study, design):
    return study.space.canonical(study.space.encode(design))


@pytest.mark.parametrize("label", ["F5", "M95"])
def test_the_guideline_keyboard_is_reached_and_scores_better_than_the_worst(label):
    study = kb.study(label)
    result = evaluate_design(study, kb.guideline(label), 1)
    (case,) = result.evaluation.cases
    assert case.status == "reached", case
    assert result.evaluation.rula < 7 and result.evaluation.fatigue < 1
    # the resting hands were under the desk: the start was moved out of it, and the breakdown says so
    assert case.start_moved_deg is not None and 0 < case.start_moved_deg < 60
    assert case.start_collision[0] in ("right_forearm", "right_hand", "left_forearm", "left_hand")
    assert case.start_collision[1] in ("desk_top", "keyboard")
    row = case.as_dict()
    assert row["start_moved_deg"] == case.start_moved_deg and row["start_moved_joint"] == case.start_moved_joint
    html = breakdown_html([row])
    assert "start moved" in html and case.start_collision[1] in html


def test_a_body_through_the_desk_is_invalid_start_naming_the_pair():
    study = kb.study("M95")
    result = evaluate_design(study, kb.through_the_desk("M95"), 1)
    (case,) = result.evaluation.cases
    assert case.status == "invalid_start"
    assert case.blocked_by == ("right_thigh", "desk_top") and case.start_moved_deg is None
    assert "it collides: right_thigh against desk_top" in breakdown_html([case.as_dict()])


def test_a_given_start_is_the_first_posture_of_the_plan():
    elbow = 1.2
    for study in (kb.study("F5", start={"right_elbow_flexion": elbow}),
                  dataclasses.replace(kb.study("F5"), start={"right_elbow_flexion": elbow}),
                  dataclasses.replace(kb.study("F5", start={"right_elbow_flexion": elbow}),
                                      start={"right_elbow_flexion": 0.3})):      # the task's wins
        x = _x(study, {**kb.guideline("F5"), "desk_edge": 0.5, "keyboard_x": 0.6})   # nothing over the hands
        case, score = evaluate_case(study, x, 1, 0, 0)
        q0 = case.result.path[0]
        model = case.model
        assert q0[model.tree.index("right_elbow_flexion")] == elbow
        others = [j for j in range(model.tree.n) if model.tree.names[j] != "right_elbow_flexion"]
        assert np.array_equal(q0[others], model.q_home[others]) and score.start_moved_deg is None


@pytest.mark.parametrize("start, match", [
    ("hands_on_thighs", r"task 'type'\.start.*mapping \{joint name"),
    ({"right_elbow": 1.0}, r"task 'type'\.start.*right_elbow.*allowed joint names: .*right_elbow_flexion"),
    ({"right_elbow_flexion": 3.0}, r"task 'type'\.start\['right_elbow_flexion'\].*allowed: 0\.0000 to 2\.6180 rad"),
    ({"right_elbow_flexion": math.nan}, r"task 'type'\.start\['right_elbow_flexion'\]"),
    ({}, r"task 'type'\.start"),
])
def test_a_bad_start_is_an_input_error_naming_the_field_and_the_allowed_values(start, match):
    with pytest.raises(InputError, match=match):
        kb.study("F5", start=start)


def test_a_bad_study_start_is_an_input_error_too():
    with pytest.raises(InputError, match=r"^start.*allowed joint names"):
        dataclasses.replace(kb.study("F5"), start={"elbow": 1.0})


def test_the_moved_start_is_the_same_here_twice_and_on_two_workers():
    study = kb.study("F5")
    x = _x(study, kb.guideline("F5"))
    here = evaluate_design(study, x, 1)
    again = evaluate_design(study, x, 1)
    pool = get_memmapping_executor(2)
    workers = evaluate_design(study, x, 1, map_cases=lambda job, indices: [f.result() for f in
                                                                        [pool.submit(job, *i) for i in indices]])
    rows = [r.evaluation.cases[0].as_dict() for r in (here, again, workers)]
    assert rows[0]["start_moved_deg"] is not None and rows[0] == rows[1] == rows[2]
    case, _ = evaluate_case(study, x, 1, 0, 0)
    other, _ = evaluate_case(study, x, 1, 0, 0)
    assert np.array_equal(case.result.path[0], other.result.path[0])
    assert np.array_equal(case.start.q, case.result.path[0])


def test_a_start_is_part_of_the_studys_definition():
    study = kb.study("F5")
    recorded = fingerprint(study)
    assert changed_parts(recorded, dataclasses.replace(study, start={"right_elbow_flexion": 1.0})) == ["tasks"]
    assert changed_parts(recorded, kb.study("F5", start={"right_elbow_flexion": 1.0})) == ["tasks"]
    assert changed_parts(recorded, study) == []
