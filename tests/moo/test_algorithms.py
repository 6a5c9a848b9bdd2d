"""The search algorithms by name (moo.search.algorithms): each runs the small real study
reproducibly on any number of workers, records itself in the folder, does not depend on its
budget (what bench/front_quality.py relies on), and a wrong name is refused naming the choices."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from kinematics import InputError
from moo.search.algorithms import ALGORITHMS, build_algorithm, reference_directions
from moo.search.archive import ARCHIVE, Archive
from moo.search.run import resume, run_study
from moo.search.schema import check_meta
from moo.study import DEFAULT_ALGORITHM
from tests.moo.small_study import STUDY


def _designs(out, up_to: int | None = None) -> dict:
    with Archive(out / ARCHIVE) as archive:
        return {r["x_key"]: r["F"] for r in archive.evaluations() if up_to is None or r["generation"] <= up_to}


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_same_designs_on_two_workers_and_with_a_longer_budget(algorithm, tmp_path):
    one = run_study(STUDY, seed=4, pop_size=6, n_gen=2, n_jobs=1, out=tmp_path / "one", algorithm=algorithm)
    longer = run_study(STUDY, seed=4, pop_size=6, n_gen=4, n_jobs=2, out=tmp_path / "longer", algorithm=algorithm)
    assert (tmp_path / "one" / "front.csv").read_text() != ""
    assert json.loads((tmp_path / "one" / "study.json").read_text())["config"]["algorithm"] == algorithm
    # its first two generations are the two-generation run, design for design: the algorithm
    # does not know its budget, and 2 workers evaluate what 1 does
    assert _designs(tmp_path / "longer", up_to=2) == _designs(tmp_path / "one")
    assert len(longer.X) > len(one.X) >= 6


def test_each_name_is_its_algorithm_from_the_same_start(tmp_path):
    built = {name: type(build_algorithm(name, 24, 4)).__name__ for name in ALGORITHMS}
    assert built == {"nsga2": "NSGA2", "nsga3": "NSGA3", "smsemoa": "SMSEMOA", "agemoea2": "AGEMOEA2"}
    assert all(build_algorithm(name, 24, 4).n_offsprings == 24 for name in ALGORITHMS)   # a whole generation
    for algorithm in ALGORITHMS:
        run_study(STUDY, seed=2, pop_size=6, n_gen=2, n_jobs=1, out=tmp_path / algorithm, algorithm=algorithm)
    # the same seeded Latin hypercube start for every algorithm
    starts = [set(_designs(tmp_path / a, up_to=1)) for a in ALGORITHMS]
    assert len(starts[0]) == 6 and all(s == starts[0] for s in starts)


def test_the_study_names_its_algorithm_and_resume_keeps_it(tmp_path):
    study = dataclasses.replace(STUDY, algorithm="nsga3")
    out = tmp_path / "r"
    full = run_study(study, seed=1, pop_size=6, n_gen=2, n_jobs=1, out=out)
    with Archive(out / ARCHIVE) as archive:
        assert archive.meta()["config"]["algorithm"] == "nsga3"
    again = resume(out, study=study)        # replays the archive: nothing left to compute
    assert np.array_equal(again.X, full.X)
    nsga2 = run_study(STUDY, seed=1, pop_size=6, n_gen=2, n_jobs=1, out=tmp_path / "n")
    assert STUDY.algorithm == DEFAULT_ALGORITHM and not np.array_equal(nsga2.X, full.X)


def test_nsga3_directions_fit_the_population():
    for n_obj, pop_size in ((4, 24), (4, 48), (2, 20), (5, 40), (1, 8)):
        dirs = reference_directions(n_obj, pop_size)
        assert dirs.shape[1] == n_obj and 1 <= len(dirs) <= pop_size
        assert np.allclose(dirs.sum(axis=1), 1.0)
    assert len(reference_directions(4, 20)) == 20 and len(reference_directions(4, 34)) == 20


def test_a_wrong_algorithm_is_refused_naming_the_choices(tmp_path):
    with pytest.raises(InputError, match="algorithm.*nsga2.*agemoea2"):
        dataclasses.replace(STUDY, algorithm="cmaes")
    with pytest.raises(InputError, match="algorithm.*nsga3"):
        run_study(STUDY, pop_size=4, n_gen=1, algorithm="NSGA2")
    with pytest.raises(InputError, match="algorithm"):
        build_algorithm("random", 4, 2)
    with pytest.raises(InputError, match="config.algorithm"):
        check_meta({"seed": 1, "config": {"pop_size": 4, "n_gen": 1, "backend": "loky", "algorithm": "<b>"}},
                   tmp_path)
