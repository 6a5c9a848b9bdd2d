"""Posture only where it means something: the everyone-reaches constraint, the value of a design
where nobody reaches, and a knee point that never trades reach away."""

import dataclasses

import numpy as np
import pytest

from ergo.evaluate import UNREACHED, CaseScore
from kinematics import InputError
from moo.definition import changed_parts, fingerprint
from moo.report.decision import ideal_distance, select_designs
from moo.search.faults import penalty
from moo.search.indicators import non_dominated
from moo.search.problem import Evaluator, LayoutProblem
from moo.search.results import StudyResult, reach_rule
from moo.study import EVERYONE_REACHES, design_result, evaluate_design
from moo.summary import study_record, summary_from_record
from tests.moo.small_study import LAYOUT, STUDY

# The part placement with RULA too: a posture objective to win or lose.
POSTURE = dataclasses.replace(STUDY, name="small_part_posture", objectives=("accessibility", "rula", "fatigue"))
FREE = dataclasses.replace(POSTURE, reach_constraint="none")
NEAR, FAR = {"part_x": 0.25, "part_y": 0.30}, {"part_x": -0.45, "part_y": 0.55}   # FAR: 0.71 m, arm 0.65 m


def scored(rula, fatigue, reached, label="R", visible=None):
    return CaseScore(label=label, task="t", status="reached" if reached else "out_of_reach", reached=reached,
                     distance=0.0 if reached else 0.2, n_steps=5, interventions=(), reach_margin=0.0, rula=rula,
                     rula_worst=rula, rula_action_level=1, rula_arm="right", rula_driver="upper_arm",
                     rula_load_driven=False, fatigue=fatigue, fatigue_joint="j1", exhausted=(), visible=visible,
                     visible_fraction=None, gaze_angle_deg=None,
                     visibility=None if visible is None else float(visible))


def result_of(study, F, G=None, breakdowns=None):
    F = np.asarray(F, dtype=float)
    G = np.zeros((len(F), len(study.constraint_names))) if G is None else np.asarray(G, dtype=float)
    X = np.column_stack([np.linspace(0, 0.1, len(F)), np.linspace(0.1, 0.2, len(F))])
    return StudyResult(study=study, seed=0, X=X, F=F, G=G, front=non_dominated(F * [-1, 1, 1], G),
                       designs=[study.space.decode(x) for x in X], breakdowns=breakdowns or [[] for _ in F],
                       history=[], config={})


def test_everyone_reaches_is_the_default_constraint():
    assert POSTURE.reach_constraint == "everyone" and POSTURE.constraint_names == (EVERYONE_REACHES,)
    assert FREE.constraint_names == ()
    problem = LayoutProblem(POSTURE, Evaluator(POSTURE, 0))
    assert problem.n_ieq_constr == 1 and not problem.internal_constraint
    assert LayoutProblem(FREE, Evaluator(FREE, 0)).internal_constraint
    assert penalty(POSTURE)[1].shape == (1,) and penalty(FREE)[1].shape == (0,)
    with pytest.raises(InputError, match="reach_constraint.*everyone.*none"):
        dataclasses.replace(POSTURE, reach_constraint="all")


def test_a_design_where_nobody_reaches_cannot_win_on_posture():
    # Real plans: the far part is beyond the arm, the near one is reached.
    near, far = evaluate_design(POSTURE, NEAR, seed=1), evaluate_design(POSTURE, FAR, seed=1)
    assert near.evaluation.accessibility == 1 and far.evaluation.accessibility == 0
    assert far.objectives["rula"] == UNREACHED["rula"] == 7 and far.objectives["fatigue"] == UNREACHED["fatigue"]
    assert near.objectives["rula"] < far.objectives["rula"] and near.objectives["fatigue"] < far.objectives["fatigue"]
    assert near.G.tolist() == [0.0] and far.G.tolist() == [1.0]           # one case missed
    F, G = np.array([near.F, far.F]), np.array([near.G, far.G])
    assert non_dominated(F, G).tolist() == [0]
    # Without the constraint, the unreached design still loses on posture: dominated outright.
    free = [evaluate_design(FREE, d, seed=1) for d in (NEAR, FAR)]
    assert non_dominated(np.array([r.F for r in free])).tolist() == [0]


def test_posture_of_a_design_is_over_its_reached_cases():
    # Three robots: in design A only the relaxed one that gave up (RULA 1) and one reaching at 4;
    # in design B nobody reaches, all relaxed. A's RULA is 4 (not the mean 2.3), B's the worst.
    x = LAYOUT.space.canonical([0.0, 0.0, 0.0])
    a = design_result(LAYOUT, x, [scored(1, 0.0, False, "r1", True), scored(4, 0.3, True, "r2", True),
                                  scored(1, 0.0, False, "r3", True)], 0.0)
    b = design_result(LAYOUT, x, [scored(1, 0.0, False, f"r{k}", True) for k in (1, 2, 3)], 0.0)
    assert a.objectives["rula"] == 4.0 and a.objectives["fatigue"] == pytest.approx(0.3)
    assert b.objectives["rula"] == 7.0 and b.objectives["fatigue"] == 1.0
    assert a.G.tolist() == [2.0] and b.G.tolist() == [3.0]
    assert np.isfinite(b.F).all()


def test_the_knee_is_never_below_the_fronts_best_accessibility():
    # C is nearest the ideal point (normalised over the front) but reaches one case fewer.
    F = [[3, 5.0, 0.5],      # A
         [3, 4.5, 0.6],      # B
         [2, 1.0, 0.1]]      # C
    result = result_of(POSTURE, F)
    assert sorted(result.front.tolist()) == [0, 1, 2]
    assert int(np.argmin(ideal_distance(result))) == 2
    selected = select_designs(result)
    assert selected["knee"] == 0                       # A: the nearer of the two that reach most
    assert selected["best_rula"] == 2                  # C is still shown, as an extreme


def test_the_knee_rule_reads_the_breakdowns_without_an_accessibility_objective():
    study = dataclasses.replace(POSTURE, objectives=("rula", "fatigue"))
    # Design 1 is nearest the ideal point but its one case did not reach (constraint off).
    F = np.array([[5.0, 0.02], [1.5, 0.1], [1.0, 0.5]])
    cases = [[{"reached": True}], [{"reached": False}], [{"reached": True}]]
    result = StudyResult(study=study, seed=0, X=np.zeros((3, 2)) + [[0.0], [0.1], [0.2]], F=F, G=np.zeros((3, 1)),
                         front=non_dominated(F), designs=[{}] * 3, breakdowns=cases, history=[], config={})
    assert result.front.tolist() == [0, 1, 2] and int(np.argmin(ideal_distance(result))) == 1
    assert select_designs(result)["knee"] == 0          # 0 and 2 tie; the lower index


def test_the_reach_rule_is_recorded_and_told():
    record = study_record(POSTURE)
    assert record["reach_constraint"] == "everyone"
    assert summary_from_record(record).constraint_names == (EVERYONE_REACHES,)
    old = {k: v for k, v in record.items() if k != "reach_constraint"}          # a run from before
    assert summary_from_record(old).constraint_names == ()
    with pytest.raises(InputError, match="reach_constraint"):
        summary_from_record({**record, "reach_constraint": "most"})
    assert changed_parts(fingerprint(POSTURE), FREE) == ["reach_constraint"]
    some = result_of(POSTURE, [[1, 3.0, 0.2], [0, 7.0, 1.0]], G=[[0.0], [1.0]])
    assert "1 of 2 designs have every (person, task) case reached" in reach_rule(some)
    assert "front holds only designs that meet every constraint" in reach_rule(some)
    none = result_of(POSTURE, [[0, 7.0, 1.0]], G=[[1.0]])
    assert "no design meets every constraint" in reach_rule(none) and "missed: 1" in reach_rule(none)
    assert "no reach constraint" in reach_rule(result_of(FREE, [[1, 3.0, 0.2]]))
