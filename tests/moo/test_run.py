"""The optimiser: same front on any number of workers or backend, resume after SIGKILL,
NSGA-II against an exhaustive grid, bad input."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ergo.evaluate import EvaluationSettings
from kinematics import InputError
from kinematics.model import Population
from moo.search.archive import ARCHIVE, Archive
from moo.search.indicators import hypervolume, non_dominated
from moo.search.loader import load_study
from moo.search.problem import Evaluator
from moo.search.run import resume, run_study
from moo.space import Variable
from moo.study import Study, Task, evaluate_design
from tests.moo.small_study import BROKEN, STUDY

ROOT = Path(__file__).resolve().parents[2]


def front_csv(out: Path) -> str:
    return (out / "front.csv").read_text()


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("one_worker")
    run_study(STUDY, seed=3, pop_size=6, n_gen=3, n_jobs=1, out=out)
    return out


def test_the_results_folder(reference_run):
    lines = front_csv(reference_run).splitlines()
    assert lines[0] == "id,part_x,part_y,accessibility,fatigue" and len(lines) >= 2
    doc = json.loads((reference_run / "study.json").read_text())
    assert doc["seed"] == 3 and doc["config"]["pop_size"] == 6 and len(doc["history"]) == 3
    assert doc["versions"]["pymoo"] and doc["n_evaluations"] >= 6
    with Archive(reference_run / ARCHIVE) as a:
        rows = a.evaluations()
        assert len(rows) == doc["n_evaluations"] and len(a.generations()) == 3
    row = rows[0]
    assert set(row["objectives"]) == {"accessibility", "accommodation", "visibility", "rula", "fatigue"}
    assert row["breakdown"][0]["label"] == "RRR(20,20,25)" and row["breakdown"][0]["task"] == "pick"
    assert row["seconds"] > 0 and row["generation"] == 1


def test_same_front_with_two_workers(reference_run, tmp_path):
    run_study(STUDY, seed=3, pop_size=6, n_gen=3, n_jobs=2, out=tmp_path)
    assert front_csv(tmp_path) == front_csv(reference_run)


def test_same_front_on_a_dask_cluster(reference_run, tmp_path):
    import joblib
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster):
        with joblib.parallel_config(backend="dask"):
            run_study(STUDY, seed=3, pop_size=6, n_gen=3, out=tmp_path)
    assert front_csv(tmp_path) == front_csv(reference_run)


def test_an_evaluation_depends_on_the_design_and_seed_only():
    X = STUDY.space.grid(3)
    forward, _ = Evaluator(STUDY, 5, n_jobs=1)(X)
    backward, _ = Evaluator(STUDY, 5, n_jobs=2)(X[::-1])
    assert np.array_equal(forward, backward[::-1])
    a, b = evaluate_design(STUDY, X[4], 5), evaluate_design(STUDY, X[4], 5)
    assert np.array_equal(a.F, b.F) and a.evaluation.cases == b.evaluation.cases


def test_resume_after_sigkill_gives_the_same_front_and_loses_nothing(tmp_path):
    settings = dict(seed=7, pop_size=6, n_gen=5)
    whole = tmp_path / "whole"
    run_study(STUDY, n_jobs=1, out=whole, **settings)

    killed = tmp_path / "killed"
    code = ("from moo.search.run import run_study; from tests.moo.small_study import STUDY; "
            f"run_study(STUDY, n_jobs=1, out={str(killed)!r}, seed=7, pop_size=6, n_gen=5)")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT)
    target = settings["pop_size"] + 2           # two designs into the second generation
    deadline = time.time() + 120
    count = 0
    while time.time() < deadline and proc.poll() is None:
        if (killed / ARCHIVE).exists():
            try:
                with Archive(killed / ARCHIVE) as a:
                    count = a.count()
            except Exception:                    # the file is being created
                count = 0
            if count >= target:
                break
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL and count >= target
    with Archive(killed / ARCHIVE) as a:
        before = {r["x_key"]: r for r in a.evaluations()}
        generations_done = len(a.generations())
    assert generations_done < settings["n_gen"]
    assert not (killed / "front.csv").exists()

    resume(killed, study=STUDY)
    assert front_csv(killed) == front_csv(whole)
    with Archive(killed / ARCHIVE) as a:
        after = {r["x_key"]: r for r in a.evaluations()}
    assert set(before) <= set(after)                                   # nothing lost
    assert all(after[k]["F"] == before[k]["F"] and after[k]["id"] == before[k]["id"] for k in before)
    with Archive(whole / ARCHIVE) as a:
        assert {r["x_key"] for r in a.evaluations()} == set(after)       # the same designs, no extra


def test_nsga2_reaches_95_percent_of_the_grid_hypervolume_with_a_tenth_of_its_evaluations(tmp_path):
    grid = STUDY.space.grid(20)                                        # 400 designs
    for seed in (1, 2, 3):
        F, G = Evaluator(STUDY, seed, n_jobs=2)(grid)
        hv_grid = hypervolume(STUDY, F[non_dominated(F)])
        out = tmp_path / f"seed{seed}"
        result = run_study(STUDY, seed=seed, pop_size=8, n_gen=5, n_jobs=2, out=out)
        assert len(result.X) <= len(grid) // 10
        sign = np.array([-1.0, 1.0])                                   # accessibility is maximised
        Fmin = result.F * sign
        hv = hypervolume(STUDY, Fmin[non_dominated(Fmin)])
        assert hv >= 0.95 * hv_grid, (seed, hv / hv_grid)


def test_bad_input(tmp_path):
    with pytest.raises(InputError, match="bounds"):
        Variable("h", 1.0, 0.5)
    with pytest.raises(InputError, match="finite"):
        Variable("h", float("nan"), 1.0)
    with pytest.raises(InputError, match="objective"):
        Study(name="s", space=STUDY.space, build_scene=STUDY.build_scene, population=STUDY.population,
              tasks=STUDY.tasks, objectives=("accessibility", "comfort"))
    empty = tmp_path / "empty.py"
    empty.write_text("X = 1\n")
    with pytest.raises(InputError, match="does not define"):
        load_study(str(empty))
    with pytest.raises(InputError, match="build_scene=broken_scene.*CAD export"):
        evaluate_design(BROKEN, [0.5], 1)
    with pytest.raises(InputError, match=r"x\[part_y\]=2.0"):
        evaluate_design(STUDY, [0.0, 2.0], 1)
    with pytest.raises(InputError, match="pop_size"):
        run_study(STUDY, pop_size=1, n_gen=1)
    with pytest.raises(InputError, match="n_jobs"):
        Evaluator(STUDY, 1, n_jobs=0)
    run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=tmp_path / "r")
    with pytest.raises(InputError, match="already holds a run"):
        run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=tmp_path / "r")
    with pytest.raises(InputError, match="no such folder"):
        resume(tmp_path / "nowhere")


def test_visibility_without_anything_to_see_is_refused_when_the_study_is_defined():
    """A study scoring visibility where no case has anything to see would fail every design;
    the definition says so at once, naming what to add."""
    mannequins = Population.ansur_percentiles(["F5"])
    reach = Task("reach", effector="right_hand", target=(0.4, -0.2, 1.0), active=("spine", "right_arm"))
    look = Task("look", effector="right_hand", target=(0.4, -0.2, 1.0), gaze=(0.5, 0.0, 1.2),
                active=("spine", "neck", "right_arm"))
    common = dict(name="s", space=STUDY.space, build_scene=STUDY.build_scene)
    with pytest.raises(InputError, match=r"visibility needs something to see.*Task\(gaze=\.\.\.\)"):
        Study(**common, population=mannequins, tasks=[reach])
    with pytest.raises(InputError, match=r"rrr_eye"):
        Study(**common, population=STUDY.population, tasks=STUDY.tasks,
              objectives=("accessibility", "visibility"))
    Study(**common, population=mannequins, tasks=[reach, look])              # one task with a gaze target
    Study(**common, population=mannequins, tasks=[reach], objectives=("accessibility", "rula"))
    Study(**common, population=STUDY.population, tasks=STUDY.tasks, objectives=("accessibility", "visibility"),
          evaluation=EvaluationSettings(rrr_eye=(0.0, -0.3, 0.0)))
