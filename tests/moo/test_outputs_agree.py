"""Issue 25, "outputs that agree": one design number (the archive's id) everywhere, a Python
run's front equal to the command line's, front.csv's values reproducing its objectives."""

import csv

import numpy as np
import pytest

from moo.search.archive import ARCHIVE, Archive
from moo.search.results import result_from_archive
from moo.search.run import run_study
from moo.study import evaluate_design
from tests.moo.small_study import STUDY

SEED, POP, GEN = 2, 6, 3


@pytest.fixture(scope="module")
def folder_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("outputs_agree")
    run_study(STUDY, seed=SEED, pop_size=POP, n_gen=GEN, n_jobs=2, out=out)
    return out


def _rows(result) -> list:
    return sorted((r["id"], *[float(r[n]) for n in (*STUDY.space.names, *STUDY.objectives)])
                  for r in result.front_table())


def test_a_run_without_a_folder_returns_every_design_and_the_same_front(folder_run):
    memory = run_study(STUDY, seed=SEED, pop_size=POP, n_gen=GEN, n_jobs=1)
    archived = result_from_archive(STUDY, folder_run)
    assert len(memory.X) == len(archived.X) > POP          # every evaluated design, not the last population
    assert _rows(memory) == _rows(archived)                 # the same front, the same numbers
    assert sorted(memory.numbers.tolist()) == sorted(archived.numbers.tolist())


def test_archive_ids_number_designs_in_the_order_asked(folder_run, tmp_path):
    run_study(STUDY, seed=SEED, pop_size=POP, n_gen=GEN, n_jobs=1, out=tmp_path)
    with Archive(folder_run / ARCHIVE) as a, Archive(tmp_path / ARCHIVE) as b:
        two = {r["x_key"]: r["id"] for r in a.evaluations()}
        one = {r["x_key"]: r["id"] for r in b.evaluations()}
    assert two == one                   # not which worker finished first
    assert (folder_run / "front.csv").read_text() == (tmp_path / "front.csv").read_text()


def test_front_csv_has_the_archive_ids_and_reproduces_its_objectives(folder_run):
    with open(folder_run / "front.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    result = result_from_archive(STUDY, folder_run)
    assert list(rows[0])[0] == "id"
    assert sorted(int(r["id"]) for r in rows) == sorted(result.number(i) for i in result.front)
    for row in rows:
        design = {n: float(row[n]) for n in STUDY.space.names}
        again = evaluate_design(STUDY, design, SEED)
        assert [again.objectives[o] for o in STUDY.objectives] == [float(row[o]) for o in STUDY.objectives]
        i = result.row_of(int(row["id"]))
        assert np.array_equal(result.X[i], STUDY.space.encode(design))


# --------------------------------------------------------------------------- what a designer reads
def test_values_are_rounded_to_what_a_designer_can_build():
    from moo.report.display import rounded_value, value_text
    from moo.space import Variable

    length, angle = Variable("desk_height", 0.05, 0.85, unit="m"), Variable("tilt", 0.0, 25.0, unit="deg")
    assert rounded_value(length, 0.093134) == 0.093 and value_text(length, 0.60012) == "0.600 m"
    assert rounded_value(angle, 12.3456) == 12.3 and value_text(angle, 12.3456) == "12.3 deg"
    assert rounded_value(Variable("h", 0.0504, 1.0, unit="m"), 0.0504) == 0.0504     # never past a bound
    assert value_text(Variable("k", 0.0, 1.0), 0.123456) == "0.1235"            # no unit: 4 digits
    assert value_text(length, "<b>x</b>") == "<b>x</b> m"      # a received folder's text, as it is (escaped later)


def test_front_designs_on_a_bound_are_flagged(folder_run):
    import dataclasses

    from moo.report.display import bound_lines, bound_marks, bounds_hit

    result = result_from_archive(STUDY, folder_run)
    i = int(result.front[0])
    designs = [dict(d) for d in result.designs]
    designs[i]["part_x"] = STUDY.space.variables[0].low + 0.001      # within 0.5 % of the 0.9 m range
    marked = dataclasses.replace(result, designs=designs)
    assert any(h.number == result.number(i) and h.side == "lower" for h in bounds_hit(marked))
    assert bound_marks(marked, i)["part_x"] == "lower"
    assert any(line.startswith("part_x is at its lower bound -0.450 m") and f"#{result.number(i)}" in line
               for line in bound_lines(marked))


def test_the_rounded_design_is_evaluated_again(folder_run):
    from moo.report.display import rounded_check

    result = result_from_archive(STUDY, folder_run)
    i = int(result.front[0])
    check = rounded_check(STUDY, result, i)
    assert check.design == {n: round(float(result.designs[i][n]), 3) for n in STUDY.space.names}
    again = evaluate_design(STUDY, check.design, SEED)
    assert list(check.values) == [again.objectives[o] for o in STUDY.objectives]
    assert check.text.startswith("the rounded values, evaluated again:")
    assert ("(they reproduce the design's scores)" in check.text) == check.reproduces
    assert ("do NOT reproduce" in check.text) == (not check.reproduces)


def test_sentences_are_about_the_front(folder_run):
    import dataclasses

    from moo.report.decision import conflict_sentence, constant_sentences, objective_correlations, span_lines

    result = result_from_archive(STUDY, folder_run)
    F = result.F.copy()
    front = np.arange(len(F))                      # every design on the front, accessibility constant there
    F[:, 0] = 1.0
    F[:, 1] = np.linspace(0.1, 0.9, len(F))
    flat = dataclasses.replace(result, F=F, front=front)
    sentences = constant_sentences(flat)
    assert sentences and sentences[0].startswith("accessibility is constant on the front (1 for all")
    assert "reach constraint" in sentences[0]            # everyone must reach: the constraint fixes it
    assert "free to rank" not in " ".join(sentences)
    corr = objective_correlations(flat)
    assert not np.isfinite(corr.front[0, 1])
    assert conflict_sentence(corr).startswith("No correlation between objectives is defined")    # one varies
    # three objectives: the pair named is the one that conflicts on the front, not over all designs
    corr = dataclasses.replace(corr, objectives=("a", "b", "c"), n_front=5,
                               archive=np.array([[1, -0.9, 0.1], [-0.9, 1, 0.2], [0.1, 0.2, 1]]),
                               front=np.array([[1, 0.3, 0.2], [0.3, 1, -0.6], [0.2, -0.6, 1]]))
    assert corr.most_conflicting()[:2] == ("b", "c")
    assert conflict_sentence(corr).startswith("The most conflicting objectives on the front are b and c "
                                              "(\u03c1 \u22120.60 over the 5 front designs")
    lines = span_lines(result)
    assert len(lines) == 1 or "not a recommended range" in lines[0]


def test_the_cli_summary_names_the_knee_by_its_id(folder_run):
    from moo.report.decision import select_designs
    from moo.report.designs import knee_lines
    from moo.report.display import rounded_check

    result = result_from_archive(STUDY, folder_run)
    knee = select_designs(result)["knee"]
    lines = knee_lines(result, rounded_check(STUDY, result, knee))
    head = next(line for line in lines if line.startswith("knee design #"))
    assert head.startswith(f"knee design #{result.number(knee)}: part_x = ")
    assert any("the rounded values, evaluated again" in line for line in lines)
    assert lines[0].startswith("objectives: ")


# --------------------------------------------------------------------------- cedo view
def test_the_viewer_lists_the_front_by_id_and_opens_on_the_knee(folder_run):
    from moo.report.decision import select_designs
    from moo.view import Viewer

    v = Viewer(folder_run, STUDY, check_rounded=False)
    result = v.result
    assert v.front == sorted(v.front, key=result.number)
    assert v.front[v.knee] == select_designs(result)["knee"]
    labels = v.front_labels()
    assert [int(label[1:label.index(":")]) for label in labels] == [result.number(i) for i in v.front]
    assert labels[v.knee].endswith(" (knee)") and sum(label.endswith(" (knee)") for label in labels) == 1
    table = v.front_markdown()
    rows = [line for line in table.splitlines() if line.startswith("| ")]
    assert max(line.count("|") for line in rows) <= len(STUDY.objectives) + 3      # narrow tables
    for i in v.front:
        assert any(line.startswith(f"| {result.number(i)} ") for line in rows)


def test_the_camera_frames_the_scene():
    from moo.view.stage import VIEW_DIRECTION, framing

    points = np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 1.5]])
    fov = np.radians(75.0)
    position, look_at = framing(points, fov)
    assert np.allclose(look_at, [1.0, 0.5, 0.75])
    radius = np.linalg.norm(points[1] - points[0]) / 2
    distance = np.linalg.norm(position - look_at)
    assert radius / np.sin(fov / 2) <= distance <= 1.3 * radius / np.sin(fov / 2)     # in view, not tiny
    assert np.allclose((position - look_at) / distance, VIEW_DIRECTION)


# --------------------------------------------------------------------------- the Python user
def test_a_design_result_prints_as_a_table_and_exports_csv(tmp_path):
    result = evaluate_design(STUDY, {"part_x": 0.2, "part_y": 0.3}, SEED)
    text = str(result)
    assert len(text) < 1000 and "DesignResult(" not in text
    lines = text.splitlines()
    assert lines[0] == "design: part_x = 0.2, part_y = 0.3" and lines[1].startswith("objectives: accessibility ")
    assert lines[2].split()[:4] == ["person", "task", "status", "reached"]
    assert str(result.evaluation).splitlines()[0] == lines[1]
    rows = result.table()
    assert len(rows) == len(result.evaluation.cases) and rows[0]["part_x"] == 0.2 and rows[0]["task"] == "pick"
    path = result.to_csv(tmp_path / "breakdown.csv")
    with open(path, newline="") as fh:
        back = list(csv.DictReader(fh))
    assert [r["person"] for r in back] == [r["person"] for r in rows]
    assert float(back[0]["fatigue"]) == rows[0]["fatigue"]


@pytest.mark.slow
def test_building_the_package_leaves_no_build_folder(tmp_path):
    """``pip install .`` builds a wheel in the source tree; setup.py sends setuptools' build folder
    to a temporary directory, so no build/ is left in the checkout."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    tracked = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    tree = tmp_path / "checkout"
    for name in [*tracked.stdout.splitlines(), "setup.py"]:
        if (root / name).is_file():
            (tree / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / name, tree / name)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "-q", "-w", str(tmp_path / "w")],
                           cwd=tree, capture_output=True, text=True, timeout=600)
    if built.returncode != 0:
        pytest.skip(f"pip cannot build here (no index?): {built.stderr[-300:]}")
    assert list((tmp_path / "w").glob("cedo-*.whl")) and not (tree / "build").exists()
