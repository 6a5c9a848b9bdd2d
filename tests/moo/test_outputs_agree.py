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
