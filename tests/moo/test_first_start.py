"""The first start (issue 25): a cold numba cache compiles once, on two workers, with a note; a run
without a terminal prints one line a generation; the front is the same either way."""

import io
import re

import numpy as np

from kinematics import compiled
from moo.search.problem import Evaluator
from moo.search.run import run_study
from tests.moo.small_study import STUDY


def test_kernels_cached_reads_the_probe_kernels_indexes(monkeypatch, tmp_path):
    assert isinstance(compiled.kernels_cached(), bool)
    first = compiled._probes()[0]
    monkeypatch.setattr(first._cache._cache_file, "_index_path", str(tmp_path / "absent.nbi"))
    assert compiled.kernels_cached() is False


def test_a_run_without_bars_prints_a_line_a_generation(tmp_path):
    log = io.StringIO()
    run_study(STUDY, seed=3, pop_size=4, n_gen=2, n_jobs=1, out=tmp_path, log=log)
    lines = [line for line in log.getvalue().splitlines() if line.startswith("generation")]
    assert len(lines) == 2, log.getvalue()
    pattern = r"generation (\d)/2: (\d+) evaluations, (\d+) feasible, hypervolume [0-9.]+, [0-9.]+ s"
    found = [re.fullmatch(pattern, line) for line in lines]
    assert all(found), lines
    assert [int(m[1]) for m in found] == [1, 2] and int(found[0][2]) >= 4
    assert all(int(m[3]) <= int(m[2]) for m in found)


def test_a_cold_cache_says_so_once_and_evaluates_the_first_design_alone(monkeypatch, tmp_path):
    monkeypatch.setattr("moo.search.run.kernels_cached", lambda: False)
    calls = []
    original = Evaluator._parallel

    def parallel(self, todo, known, failed, compile_beside=False):
        calls.append((len(todo), compile_beside))
        return original(self, todo, known, failed, compile_beside)

    monkeypatch.setattr(Evaluator, "_parallel", parallel)
    log = io.StringIO()
    cold = run_study(STUDY, seed=3, pop_size=4, n_gen=2, n_jobs=2, out=tmp_path / "cold", log=log)
    assert log.getvalue().count("compiling cedo's kernels") == 1
    # the first design alone (a second worker compiling the plan beside it), then the rest of generation 1
    assert calls[0] == (1, True) and calls[1][0] >= 3 and not calls[1][1]
    monkeypatch.setattr("moo.search.run.kernels_cached", lambda: True)
    warm = run_study(STUDY, seed=3, pop_size=4, n_gen=2, n_jobs=2, out=tmp_path / "warm", log=io.StringIO())
    assert (tmp_path / "cold" / "front.csv").read_bytes() == (tmp_path / "warm" / "front.csv").read_bytes()
    rows = [np.unique(np.hstack([r.X, r.F]), axis=0) for r in (cold, warm)]   # archive order is completion order
    np.testing.assert_array_equal(*rows)
