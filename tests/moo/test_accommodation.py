"""Accommodation: the share of people all of whose tasks reached, as an objective, as a share
constraint (reach_constraint=0.9), and where a designer reads it (design result, report, front
table, cedo view, command line); sampled populations in studies and study files."""

import dataclasses
import textwrap

import numpy as np
import pytest

from ergo.evaluate import CaseScore
from kinematics import InputError
from kinematics.model import Population
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.definition import changed_parts, fingerprint
from moo.report import write_report
from moo.search.faults import penalty
from moo.search.indicators import non_dominated
from moo.search.loader import load_study
from moo.search.problem import Evaluator, LayoutProblem
from moo.search.results import StudyResult, accommodation, accommodation_line, reach_rule
from moo.search.run import run_study
from moo.space import DesignSpace, Variable
from moo.study import EVERYONE_REACHES, SHARE_ACCOMMODATED, Study, Task, design_result, evaluate_design
from moo.summary import study_record, summary_from_record
from moo.text import markdown_text
from moo.view.app import Viewer
from tests.moo.small_study import LAYOUT

SHARE = dataclasses.replace(LAYOUT, name="layout_share", objectives=("accessibility", "accommodation", "rula"),
                            reach_constraint=0.6)


def scored(reached, label):
    return CaseScore(label=label, task="t", status="reached" if reached else "out_of_reach", reached=reached,
                     distance=0.0 if reached else 0.2, n_steps=5, interventions=(), reach_margin=0.0, rula=3,
                     rula_worst=3, rula_action_level=1, rula_arm="right", rula_driver="upper_arm",
                     rula_load_driven=False, fatigue=0.2, fatigue_joint="j1", exhausted=(), visible=None,
                     visible_fraction=None, gaze_angle_deg=None)


# --------------------------------------------------------------------------- the setting
@pytest.mark.parametrize("value", [0.0, -0.1, 1.5, float("nan"), float("inf"), True, "most", None, [0.9], "0.9"])
def test_a_bad_reach_constraint_names_the_field_and_the_allowed_values(value):
    with pytest.raises(InputError, match=r"^reach_constraint=.*everyone.*none"):
        dataclasses.replace(LAYOUT, reach_constraint=value)


def test_a_share_is_a_constraint_on_the_people_accommodated():
    assert SHARE.reach_constraint == 0.6 and SHARE.constraint_names == (SHARE_ACCOMMODATED,)
    assert dataclasses.replace(LAYOUT, reach_constraint=1).reach_constraint == 1.0
    assert LAYOUT.objectives == ("accessibility", "visibility", "rula", "fatigue")    # not chosen by default
    problem = LayoutProblem(SHARE, Evaluator(SHARE, 0))
    assert problem.n_ieq_constr == 1 and problem.n_obj == 3
    F, G = penalty(SHARE)
    assert F[1] == 0.0 and G.shape == (1,)                       # a failed design: nobody accommodated
    x = LAYOUT.space.canonical([0.0, 0.0, 0.0])
    # Three robots; ceil(0.6 * 3) = 2 must be accommodated.
    one = design_result(SHARE, x, [scored(False, "r1"), scored(True, "r2"), scored(False, "r3")], 0.0)
    two = design_result(SHARE, x, [scored(True, "r1"), scored(True, "r2"), scored(False, "r3")], 0.0)
    three = design_result(SHARE, x, [scored(True, f"r{k}") for k in (1, 2, 3)], 0.0)
    assert [r.G.tolist() for r in (one, two, three)] == [[1.0], [0.0], [-1.0]]
    assert [r.objectives["accommodation"] for r in (one, two, three)] == pytest.approx([1 / 3, 2 / 3, 1.0])
    assert two.F.tolist() == pytest.approx([-2.0, -2 / 3, 3.0])      # minimised: the maximised ones negated
    assert non_dominated(np.array([one.F, two.F]), np.array([one.G, two.G])).tolist() == [1]
    # The everyone rule counts cases missed; 0.6 lets the two-of-three design in.
    everyone = dataclasses.replace(SHARE, reach_constraint="everyone")
    assert design_result(everyone, x, list(two.evaluation.cases), 0.0).G.tolist() == [1.0]


def test_the_share_is_recorded_and_fingerprinted():
    record = study_record(SHARE)
    assert record["reach_constraint"] == 0.6 and record["objectives"] == ["accessibility", "accommodation", "rula"]
    summary = summary_from_record(record)
    assert summary.reach_constraint == 0.6 and summary.constraint_names == (SHARE_ACCOMMODATED,)
    with pytest.raises(InputError, match="reach_constraint"):
        summary_from_record({**record, "reach_constraint": 1.5})
    assert changed_parts(fingerprint(SHARE), dataclasses.replace(SHARE, reach_constraint=0.9)) == ["reach_constraint"]
    assert changed_parts(fingerprint(SHARE), dataclasses.replace(SHARE, reach_constraint="everyone")) \
        == ["reach_constraint"]
    assert dataclasses.replace(LAYOUT, reach_constraint="everyone").constraint_names == (EVERYONE_REACHES,)


def _result(study, breakdowns, G):
    n = len(breakdowns)
    X = np.column_stack([np.linspace(-0.1, 0.1, n)] * 3)
    F = np.array([[float(sum(c["reached"] for c in b))] for b in breakdowns])
    study = dataclasses.replace(study, objectives=("accessibility",))
    return StudyResult(study=study, seed=0, X=X, F=F, G=np.asarray(G, dtype=float), front=non_dominated(-F, G),
                       designs=[study.space.decode(x) for x in X], breakdowns=breakdowns, history=[], config={})


def test_the_reach_rule_and_the_accommodation_line_tell_the_share():
    people = [{"label": f"r{k}", "reached": r} for k, r in ((1, True), (2, True), (3, False))]
    everybody = [{"label": f"r{k}", "reached": True} for k in (1, 2, 3)]
    result = _result(SHARE, [people, everybody, []], [[0.0], [-1.0], [2.0]])
    assert accommodation(result)[:2].tolist() == pytest.approx([2 / 3, 1.0]) and np.isnan(accommodation(result)[2])
    rule = reach_rule(result)
    assert "at least 60% of the people accommodated (reach_constraint=0.6: 2 of 3 people" in rule
    assert "2 of 3 designs meet it" in rule and "front holds only designs that meet every constraint" in rule
    line = accommodation_line(result)
    assert line.startswith("people accommodated (every task reached): best design 3 of 3 (100%)")
    assert "front designs 3 of 3 (100%)" in line
    none = _result(SHARE, [people], [[1.0]])
    assert "fewest people short: 1" in reach_rule(none)


# --------------------------------------------------------------------------- real people, real plans
def shelf_scene(design: dict) -> Scene:
    return Scene("shelf").add_target("part", (0.30, -0.2, design["shelf_z"]))


PEOPLE = Population.sampled(6, seed=4)
SHELF = Study(
    name="shelf_sampled", description="Six sampled people reach a part on a shelf",
    space=DesignSpace([Variable("shelf_z", 1.0, 2.2, unit="m")]), build_scene=shelf_scene,
    population=PEOPLE, tasks=[Task("reach", effector="right_hand", target="part", active=("spine", "right_arm"))],
    objectives=("accessibility", "accommodation", "rula"), reach_constraint=0.5,
    planner=PlannerSettings(step=0.04, eps=0.02),
)


def test_a_high_shelf_accommodates_only_the_tall():
    low, high = evaluate_design(SHELF, {"shelf_z": 1.0}, seed=1), evaluate_design(SHELF, {"shelf_z": 2.0}, seed=1)
    assert low.objectives["accommodation"] == 1.0 and low.G.tolist() == [-3.0]
    fitted = [c.label for c in high.evaluation.cases if c.reached]
    assert 0 < len(fitted) < len(PEOPLE)
    assert high.objectives["accommodation"] == pytest.approx(len(fitted) / 6)
    stature = {label: a.stature_m for label, a in zip(PEOPLE.labels, PEOPLE.members, strict=True)}
    assert min(stature[k] for k in fitted) > min(stature.values())          # the shortest is left out


@pytest.fixture(scope="module")
def shelf_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("shelf_sampled")
    return run_study(SHELF, seed=1, pop_size=4, n_gen=2, n_jobs=1, out=out)


def test_the_report_and_the_front_table_show_the_people_accommodated(shelf_run):
    result = shelf_run
    report = write_report(result, plots=[]).read_text(encoding="utf-8").replace("&#x27;", "'")
    assert "<th>accommodated</th>" in report and "accommodation (max)" in report
    assert esc_line(accommodation_line(result)) in report
    for i in result.front:
        assert f">{accommodation(result)[i] * 6:.0f} / 6<" in report
    assert "at least 50% of the people accommodated (reach_constraint=0.5: 3 of 6 people" in report
    labels = {f"F-00{k}" for k in (1, 3, 5)} | {f"M-00{k}" for k in (2, 4, 6)}
    assert all(label in report for label in labels)


def esc_line(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def test_cedo_view_lists_the_people_accommodated(shelf_run):
    app = Viewer(shelf_run.out, SHELF)
    table = app.front_markdown()
    assert markdown_text(accommodation_line(shelf_run)) in table and "| accommodated |" in table
    first = table[table.index("| # |"):].split("\n\n")[0]           # the objectives' table, then the variables'
    rows = [line for line in first.splitlines() if line.startswith("| ") and not line.startswith("| #")]
    assert len(rows) == len(shelf_run.front)
    assert all(line.rstrip(" |").endswith("/ 6") for line in rows)


# --------------------------------------------------------------------------- study files
STUDY_FILE = '''
from kinematics.model import Population
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task


def scene(design):
    s = Scene("s")
    s.add_target("part", (0.4, -0.2, design["z"]))
    return s


population = Population.sampled(20, seed={seed}, share_female=0.3)
STUDY = Study(name="sampled_file", space=DesignSpace([Variable("z", 0.8, 1.4)]), build_scene=scene,
              population=population, tasks=[Task("reach", effector="right_hand", target="part")],
              objectives=("accommodation", "rula"), reach_constraint=0.9)
'''


def test_a_study_file_names_a_sampled_population(tmp_path):
    for seed in (1, 2):
        (tmp_path / f"s{seed}.py").write_text(textwrap.dedent(STUDY_FILE.replace("{seed}", str(seed))))
    a, again, b = (load_study(str(tmp_path / name)) for name in ("s1.py", "s1.py", "s2.py"))
    assert [m.label for m in a.members][:3] == ["M-001", "F-002", "M-003"]
    assert sum(m.anthropometry.sex == "female" for m in a.members) == 6
    assert a.reach_constraint == 0.9 and a.objectives == ("accommodation", "rula")
    assert fingerprint(a) == fingerprint(again)                      # the same people every time
    assert changed_parts(fingerprint(a), b) == ["population"]
