"""A design whose evaluation raises in the study's code: archived as a failure (message and
traceback), infeasible for NSGA-II, listed in the report; the run goes on. ``--fail-fast``
stops instead; resume re-uses failures unless ``--retry-failed``."""

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from moo.search.archive import ARCHIVE, Archive
from moo.search.faults import FAILED_VIOLATION
from moo.search.problem import Evaluator
from moo.search.run import resume, run_study
from tests.moo import fault_studies
from tests.moo.fault_studies import FAILING, X_LIMIT, Y_LIMIT

ROOT = Path(__file__).resolve().parents[2]
REF = "tests.moo.fault_studies:FAILING"


def cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "moo.cli", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)


def bad(design: dict) -> bool:
    return design["part_x"] > X_LIMIT or design["part_y"] < Y_LIMIT


def test_the_run_goes_on_and_archives_the_failures(tmp_path):
    out = tmp_path / "out"
    result = run_study(FAILING, seed=3, pop_size=6, n_gen=3, n_jobs=2, out=out)
    with Archive(out / ARCHIVE) as a:
        failures, rows = a.failures(), a.evaluations()
    assert failures and rows
    assert all(bad(f["design"]) for f in failures) and not any(bad(r["design"]) for r in rows)
    runtime = [f for f in failures if f["design"]["part_x"] > X_LIMIT]
    assert runtime and all("no room for the part" in f["message"] for f in runtime)
    assert all("RuntimeError" in f["traceback"] and "failing_scene" in f["traceback"] for f in runtime)
    assert all(f["message"].startswith("InputError: ") for f in failures)    # build_scene names the builder
    # the front holds only designs that were evaluated
    assert len(result.X) == len(rows) and not any(bad(result.designs[i]) for i in result.front)
    front = (out / "front.csv").read_text().splitlines()[1:]
    assert front and all(float(line.split(",")[1]) <= X_LIMIT for line in front)       # after the id
    doc = json.loads((out / "study.json").read_text())
    assert doc["incidents"] == [f"{len(failures)} design{'s' if len(failures) > 1 else ''} failed in the study's "
                                "code and counted as infeasible"]
    assert [f["design"] for f in doc["failures"]] == [f["design"] for f in failures]


def test_a_failed_design_is_infeasible_at_the_worst_of_each_objective():
    X = np.array([[0.0, 0.3], [0.4, 0.3]])                  # the second fails
    F, G, failed = Evaluator(FAILING, 1, n_jobs=1).evaluate(X)
    assert failed.tolist() == [False, True]
    assert F[1].tolist() == [0.0, 1.0]                      # accessibility 0 (of 1 case), fatigue 1
    # the study's one constraint, everyone reaches: met by the first, violated by the failure
    assert G.shape == (2, 1) and G[0, 0] <= 0 and G[1, 0] == FAILED_VIOLATION
    free = dataclasses.replace(FAILING, reach_constraint="none")
    assert Evaluator(free, 1, n_jobs=1).evaluate(X)[1].shape == (2, 0)      # no constraints at all


def test_the_cli_lists_the_failures_and_debug_prints_the_first_traceback(tmp_path):
    out = tmp_path / "out"
    proc = cli("run", REF, "--seed", "3", "--pop-size", "6", "--n-gen", "2", "--n-jobs", "2", "--out", str(out),
               "--debug")
    assert proc.returncode == 0, proc.stderr
    assert "failed in the study's code and counted as infeasible" in proc.stdout
    assert "failed: part_x=" in proc.stdout
    assert "traceback of the first failed design" in proc.stderr and "Traceback" in proc.stderr
    html = (out / "report.html").read_text()
    assert 'id="incidents"' in html and "Failed designs" in html
    assert "raised RuntimeError: no room for the part beyond x = 0.2" in html       # the messages are listed


def test_fail_fast_stops_at_the_first_failure(tmp_path):
    out = tmp_path / "out"
    proc = cli("run", REF, "--seed", "3", "--pop-size", "6", "--n-gen", "2", "--n-jobs", "1", "--out", str(out),
               "--fail-fast")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: design part_x=") and "failed: InputError: build_scene=failing_scene" in lines[0]
    assert f"run 'cedo resume {out} --retry-failed' to continue" in lines[0]
    with Archive(out / ARCHIVE) as a:
        assert len(a.failures()) == 1


def test_resume_reuses_failures_unless_asked_to_retry_them(tmp_path):
    out = tmp_path / "out"
    fault_studies.CALLS.clear()
    run_study(FAILING, seed=4, pop_size=6, n_gen=2, n_jobs=1, out=out, study_ref=REF)
    front = (out / "front.csv").read_text()
    with Archive(out / ARCHIVE) as a:
        failed = a.failures()
    assert failed and len(fault_studies.CALLS) >= len(failed)

    fault_studies.CALLS.clear()
    resume(out, study=fault_studies.FAILING, n_jobs=1)
    assert fault_studies.CALLS == []                        # nothing evaluated again
    assert (out / "front.csv").read_text() == front

    resume(out, study=fault_studies.FAILING, n_jobs=1, retry_failed=True)
    assert sorted(map(str, fault_studies.CALLS)) == sorted(str(f["design"]) for f in failed)   # each once
    with Archive(out / ARCHIVE) as a:
        assert [f["design"] for f in a.failures()] == [f["design"] for f in failed]  # they fail again
    assert (out / "front.csv").read_text() == front
