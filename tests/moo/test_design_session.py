"""The live design session (``cedo design``): a real viser server on the loopback, its controls
moved from Python, the population re-planned on real loky workers and compared with the
evaluation a run makes of the same design, requests superseded, designs stored into a real
archive under the folder's lock and read back by ``cedo report`` and ``cedo resume``, the
command line in a real subprocess, and the page in headless Chromium."""

import json
import pickle
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

from kinematics.errors import InputError
from moo.cli import main
from moo.definition import fingerprint
from moo.search.archive import ARCHIVE, read_snapshot, x_key
from moo.search.lock import FolderInUse
from moo.search.problem import Evaluator
from moo.search.results import result_from_archive
from moo.search.run import resume, run_study
from moo.study import CaseJob, evaluate_design, plan_design
from moo.view.design import (
    DESIGNED,
    DESIGNED_GENERATION,
    SETTLE_S,
    DesignSession,
    _NewestRequest,
    _UnlessSuperseded,
    newest_request,
    settle_delay,
)
from tests.moo import small_study
from tests.moo.browser import assert_renders_in_chromium, needs_chromium
from tests.moo.trust_files import ROOT, env, one_line_error

STUDY_REF = "tests.moo.small_study:STUDY"


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A quick run of the small study (seed 1), made once; tests copy it before writing."""
    out = tmp_path_factory.mktemp("design") / "run"
    run_study(small_study.STUDY, seed=1, pop_size=4, n_gen=2, n_jobs=1, out=out)
    return out


@pytest.fixture(scope="module")
def kinds(tmp_path_factory):
    """A started session of the study with a real, an integer and a choice variable, storing
    into a folder that does not exist yet."""
    session = DesignSession(small_study.KINDS, tmp_path_factory.mktemp("kinds") / "new")
    session.start()
    session.wait()
    yield session
    session.stop()


def _same_evaluation(mine, theirs) -> None:
    """Two DesignResults of one design: the same x, objectives, constraints and breakdown."""
    assert np.array_equal(mine.x, theirs.x)
    assert np.array_equal(mine.F, theirs.F) and np.array_equal(mine.G, theirs.G)
    assert [c.as_dict() for c in mine.evaluation.cases] == [c.as_dict() for c in theirs.evaluation.cases]
    assert mine.evaluation.objectives() == pytest.approx(theirs.evaluation.objectives(), nan_ok=True, rel=0, abs=0)


# --------------------------------------------------------------------------- the server and its controls
def test_the_server_serves_on_the_loopback_on_a_free_port_and_builds_the_scene(kinds):
    assert kinds.server.get_host() == "127.0.0.1"
    assert kinds.url == f"http://127.0.0.1:{kinds.server.get_port()}/?cedo_token={kinds.token}"
    with urllib.request.urlopen(kinds.url, timeout=10) as page:
        assert page.status == 200 and b"<html" in page.read().lower()
    # the middle of the space, its scene drawn (two posts, the part) and its robot
    assert kinds.origin == "the middle of the space"
    assert kinds.values == small_study.KINDS.space.decode(small_study.KINDS.space.centre())
    assert {o.name for o in kinds.scene.obstacles} == {"post_0", "post_1"}
    assert len(kinds._scene_handles) >= 3 and len(kinds._people) == len(kinds.cases) == 1
    assert kinds._gui["breakdown"].content == kinds.breakdown_markdown()


def test_one_control_per_variable_a_slider_in_its_bounds_integer_steps_a_dropdown(kinds):
    real, integer, choice = (kinds._gui[f"variable:{n}"] for n in ("part_x", "posts", "side"))
    assert (real.min, real.max, real.value) == (-0.45, 0.45, 0.0) and 0 < real.step <= 0.9 / 100
    assert (integer.min, integer.max, integer.step, integer.value) == (1, 3, 1, 2)
    assert list(choice.options) == ["left", "right"] and choice.value == "left"


def test_moving_a_control_replans_and_updates_the_objectives_and_the_breakdown(kinds):
    before = kinds.wait()
    kinds._gui["variable:posts"].value = 3                   # the slider, as a browser moves it
    kinds._gui["variable:side"].value = "right"              # the dropdown, as a browser sets it
    after = kinds.wait()
    assert after.request > before.request
    assert kinds.values == {"part_x": 0.0, "posts": 3, "side": "right"} == after.values
    assert {o.name for o in kinds.scene.obstacles} == {"post_0", "post_1", "post_2"}
    assert kinds.scores == after.scores and kinds._gui["breakdown"].content == kinds.breakdown_markdown()
    panel = kinds._gui["panel"].content
    assert f"request {after.request}" in panel and "| fatigue |" in panel
    assert f"{kinds.objectives['fatigue']:.4g}" in panel
    fitted = sum(c.reached for c in after.result.evaluation.cases)        # one robot, one task
    assert f"| people accommodated (every task reached) | {fitted} / 1 |" in panel
    kinds.set_value("part_x", 0.3)                           # from Python: the control follows
    assert kinds._gui["variable:part_x"].value == 0.3
    _same_evaluation(kinds.wait().result, evaluate_design(small_study.KINDS, kinds.values, kinds.seed))
    kinds.set_value("side", "left")                          # a choice by its value
    assert kinds.wait().values["side"] == "left" and kinds._gui["variable:side"].value == "left"


def test_a_move_redraws_only_the_scene_nodes_that_changed(kinds):
    """Moving the part moves its target and the robot's trace; the posts and the robot's shapes
    stay the nodes they were (a browser is sent nothing for them)."""
    kinds.set_values({"posts": 2, "side": "left", "part_x": 0.0})
    kinds.wait()
    before = dict(kinds._nodes)
    kinds.set_value("part_x", 0.05)
    kinds.wait()
    kept = {name for name, (_, handle) in kinds._nodes.items() if name in before and before[name][1] is handle}
    people = {name for name in kinds._nodes if name.startswith("/people/")}
    assert {"/scene/post_0", "/scene/post_1"} | people <= kept and people
    assert "/targets/part" in kinds._nodes and "/targets/part" not in kept
    assert set(kinds._nodes) == set(before)


def test_the_evaluation_is_the_runs_on_the_same_workers_move_after_move():
    """Three robots planned on two workers: the run's evaluation of that design and seed (the
    function a run's workers call, and the run's Evaluator), the run's trajectories."""
    study = small_study.LAYOUT
    with DesignSession(study, seed=3, workers=2) as session:
        first = session.wait()
        pool = session.pool()
        pids = set(pool._processes)
        session.set_values({"triangle_1_x": 0.2, "block_y": 0.3})
        shown = session.wait()
        assert session.pool() is pool and set(pool._processes) == pids       # built once, not per move
        x = study.space.encode(shown.values)
        _same_evaluation(shown.result, evaluate_design(study, x, 3))
        _, cases = plan_design(study, x, 3)
        for mine, theirs in zip(session.cases, cases, strict=True):
            assert np.array_equal(mine.result.path, theirs.result.path)
        _same_evaluation(first.result, evaluate_design(study, study.space.centre(), 3))
        # the run's Evaluator on joblib's loky workers in the same process (the one pool) ...
        F, G, failed = Evaluator(study, 3, n_jobs=2, backend="loky").evaluate(x[None])
        assert np.array_equal(F[0], shown.result.F) and np.array_equal(G[0], shown.result.G) and not failed[0]
        session.set_value("block_y", 0.0)                  # ... and the session goes on after it
        _same_evaluation(session.wait().result, evaluate_design(study, session.values, 3))


def test_on_a_first_start_the_first_case_compiles_alone_and_the_scores_are_the_same():
    """On a first start one worker plans the first case (compiling the kernels) before the
    others are sent, so the workers do not compile the same kernels at once; once."""
    study = small_study.LAYOUT
    with DesignSession(study, seed=3, workers=2) as session:
        session.wait()
        session._compile_first = True                    # as numba's cache is empty on a first start
        session.set_value("block_y", 0.25)
        shown = session.wait()
        assert not session._compile_first
        _same_evaluation(shown.result, evaluate_design(study, session.values, 3))


def test_a_newer_request_supersedes_an_older_one_whose_result_is_dropped():
    study = small_study.LAYOUT
    with DesignSession(study, workers=2) as session:
        session.wait()
        shown = []
        original = session._display
        session._display = lambda evaluated: (shown.append(evaluated.request), original(evaluated))
        a = session.set_value("block_y", 0.2)
        while session.status[a] == "pending":              # a is being planned on the workers ...
            time.sleep(0.001)
        b = session.set_value("block_y", 0.3)               # ... when b and c come
        c = session.set_value("triangle_2_x", -0.1)
        latest = session.wait()
        assert (latest.request, shown) == (c, [c])          # a's result and b never reach the page
        assert [session.status[r] for r in (a, b, c)] == ["superseded", "superseded", "shown"]
        assert latest.values == {"triangle_1_x": 0.0, "triangle_2_x": -0.1, "block_y": 0.3} == session.values
        block = next(o for o in session.scene.obstacles if o.name == "block")
        assert block.aabb[0][1] == pytest.approx(0.3)


def test_of_requests_made_while_the_session_is_busy_only_the_newest_is_evaluated(kinds):
    """A drag sends positions faster than designs are evaluated: while the evaluation thread
    cannot take a request (the test holds the session's condition, as the thread does between
    two evaluations), each newer request supersedes the one waiting, so only the last position
    is evaluated and shown; no timing is involved."""
    kinds.wait()
    evaluated, original = [], kinds._evaluate
    kinds._evaluate = lambda request, values: (evaluated.append(request), original(request, values))[1]
    try:
        with kinds._cond:
            a, b, c = (kinds.set_value("part_x", x) for x in (0.11, 0.12, 0.13))
            assert [kinds.status[r] for r in (a, b, c)] == ["superseded", "superseded", "pending"]
        shown = kinds.wait()
    finally:
        kinds._evaluate = original
    assert evaluated == [c] and shown.request == c and shown.values["part_x"] == 0.13
    assert kinds.status[c] == "shown"
    _same_evaluation(shown.result, evaluate_design(small_study.KINDS, kinds.values, kinds.seed))


def test_a_drag_waits_until_the_control_is_still_a_move_after_a_pause_goes_at_once():
    """settle_delay on given times (no clock): the first request and one after a pause of at
    least SETTLE_S go at once; one that followed the one before within SETTLE_S (a drag) waits
    until SETTLE_S after it, and not at all once that has passed."""
    assert settle_delay(None, 10.0, 10.0) == 0.0
    assert settle_delay(10.0, 10.0 + 2 * SETTLE_S, 10.0 + 2 * SETTLE_S) == 0.0
    assert settle_delay(10.0, 10.04, 10.05) == pytest.approx(SETTLE_S - 0.01)
    assert settle_delay(10.0, 10.04, 10.04 + SETTLE_S) == 0.0
    assert settle_delay(10.0, 10.04, 20.0) == 0.0


def test_a_worker_skips_a_case_of_a_request_that_a_newer_one_superseded():
    """Cancelling a future cannot reach the cases loky already queued for its workers: a worker
    reads the newest request's number and skips (None) a case of an older request; a case of
    the newest one is evaluate_design's; once the session has ended, every case is skipped."""
    study = small_study.KINDS
    x = study.space.canonical(study.space.centre())
    newest = _NewestRequest()
    try:
        newest.write(3)
        stale, current = (pickle.loads(pickle.dumps(_UnlessSuperseded(CaseJob(study, x, 1), r, newest.path)))
                          for r in (2, 3))
        assert newest_request(newest.path) == 3 and stale(0, 0) is None
        _, score = current(0, 0)
        assert score.as_dict() == evaluate_design(study, x, 1).evaluation.cases[0].as_dict()
    finally:
        newest.close()
    assert newest_request(newest.path) is None and current(0, 0) is None


# --------------------------------------------------------------------------- storing
def test_store_makes_the_folder_and_report_and_resume_read_it(tmp_path, capsys):
    out = tmp_path / "fresh"
    with DesignSession(small_study.STUDY, out) as session:
        session.set_values({"part_x": -0.2, "part_y": 0.3})
        stored = session.store()
        assert stored.new and stored.n_evaluations == 1 and stored.archive == out / ARCHIVE
        assert not session.store().new                      # already there: stored once
        result = session.latest.result
    snapshot = read_snapshot(out / ARCHIVE)
    (row,) = snapshot.evaluations
    assert row["generation"] == DESIGNED_GENERATION and row["x_key"] == x_key(result.x)
    assert row["F"] == result.F.tolist() and row["breakdown"] == [c.as_dict() for c in result.evaluation.cases]
    assert snapshot.meta[DESIGNED] == [row["x_key"]] and snapshot.meta["seed"] == 1
    assert snapshot.meta["definition"] == fingerprint(small_study.STUDY)
    assert json.loads((out / "study.json").read_text())["n_evaluations"] == 1
    assert (out / "front.csv").read_text().splitlines()[1].startswith("1,-0.2,0.3,")
    # the report reads it without the study's code, the design on its front
    assert main(["report", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert 'id="design-1"' in page and "small_part" in page          # the archive's id
    capsys.readouterr()
    # resume runs the study's NSGA-II into the folder: the same evaluations as a run of its own
    # (the stored design is read back if NSGA-II asks for it, and kept either way)
    resume(out, study=small_study.STUDY, n_jobs=1)
    alone = tmp_path / "alone"
    run_study(small_study.STUDY, seed=1, pop_size=small_study.STUDY.pop_size, n_gen=small_study.STUDY.n_gen,
              n_jobs=1, out=alone)
    resumed = {r["x_key"]: r["F"] for r in read_snapshot(out / ARCHIVE).evaluations if r["generation"]}
    assert resumed == {r["x_key"]: r["F"] for r in read_snapshot(alone / ARCHIVE).evaluations}
    assert read_snapshot(out / ARCHIVE).evaluations[0] == row


def test_store_into_a_run_starts_from_its_knee_with_its_seed_and_report_includes_it(run_folder, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(run_folder, out)
    before = result_from_archive(small_study.STUDY, out)
    with DesignSession(small_study.STUDY, out) as session:
        assert session.origin.startswith("the knee design of") and session.seed == 1
        knee = session.wait()
        archived = next(r for r in read_snapshot(out / ARCHIVE).evaluations if r["x_key"] == x_key(knee.x))
        assert knee.result.F.tolist() == archived["F"]                      # the run's evaluation of it
        assert [c.as_dict() for c in knee.result.evaluation.cases] == archived["breakdown"]
        assert not session.store().new
        session.set_values({"part_x": 0.05, "part_y": 0.5})
        stored = session.store()
        assert stored.new and stored.n_evaluations == len(before.X) + 1
    after = result_from_archive(None, out)
    i = [x_key(x) for x in after.X].index(x_key(session.latest.result.x))
    assert read_snapshot(out / ARCHIVE).meta[DESIGNED] == [x_key(session.latest.result.x)]
    assert main(["report", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert (f'id="design-{after.number(i)}"' in page) == (i in after.front)         # by the archive's id
    assert json.loads((out / "study.json").read_text())["history"]          # the run's history is kept


def test_a_folder_in_use_by_a_run_is_refused(tmp_path):
    out = tmp_path / "busy"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom moo.lock import FolderLock\n"
                               f"FolderLock({str(out)!r}, command='cedo run tiny').acquire()\n"
                               "print('held', flush=True)\ntime.sleep(60)"],
                              cwd=ROOT, env=env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with DesignSession(small_study.STUDY, out) as session:
            with pytest.raises(FolderInUse, match=f"is being written by process {holder.pid}"):
                session.store()
            session._store_from_gui()                            # the button: said in the panel
            assert session.message.startswith("not stored: results folder=")
        assert not (out / ARCHIVE).exists()
    finally:
        holder.kill()
        holder.wait()


# --------------------------------------------------------------------------- errors
def test_bad_input_is_an_input_error(kinds, run_folder):
    with pytest.raises(InputError, match="design variable='nope': allowed: part_x, posts, side"):
        kinds.set_value("nope", 1)
    with pytest.raises(InputError, match=r"part_x=5.0: expected a value in \[-0.45, 0.45\] m"):
        kinds.set_value("part_x", 5.0)
    with pytest.raises(InputError, match="side='up': allowed: 'left', 'right'"):
        kinds.set_value("side", "up")
    with pytest.raises(InputError, match="seed=2: the results folder"):
        DesignSession(small_study.STUDY, run_folder, seed=2)
    with pytest.raises(InputError, match="is not the study this run used"):
        DesignSession(small_study.LAYOUT, run_folder)
    with DesignSession(small_study.STUDY) as nowhere, pytest.raises(InputError, match="store needs a results folder"):
        nowhere.store()


def test_a_design_the_study_cannot_evaluate_is_shown_failed_and_not_stored(tmp_path):
    with DesignSession(small_study.BROKEN, tmp_path / "broken") as session:
        shown = session.wait()
        assert shown.result is None and "the CAD export is missing" in shown.error
        with pytest.raises(InputError, match="its evaluation failed"):
            session.store()
        assert "failed:" in session.panel_markdown()
    assert not (tmp_path / "broken").exists()


def test_the_command_line_errors_are_one_line(run_folder, capsys):
    for argv, needle in ((["design", "no_such_study"], "study='no_such_study'"),
                         (["design", STUDY_REF, "--out", str(run_folder), "--seed", "2"], "seed=2"),
                         (["design", "tests.moo.small_study:LAYOUT", "--out", str(run_folder)], "is not the study")):
        assert main(argv) == 2
        one_line_error(capsys.readouterr().err, needle)


def test_cedo_design_serves_until_interrupted(tmp_path):
    out = tmp_path / "cli"
    proc = subprocess.Popen([sys.executable, "-m", "moo.cli", "design", STUDY_REF, "--out", str(out), "--workers", "1"],
                            cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = None
        for line in proc.stdout:                 # viser prints its banner first, then cedo its line
            found = found or re.search(r"design session of small_part: (http://127\.0\.0\.1:\d+/)", line)
            if "starts from the middle of the space, seed 1" in line:
                break
        assert found, "cedo design printed no address"
        with urllib.request.urlopen(found.group(1), timeout=10) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
        assert "design session stopped" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


# --------------------------------------------------------------------------- in a browser
@needs_chromium
def test_the_design_page_renders_in_headless_chromium(kinds, tmp_path):
    requested = kinds.wait().request
    assert_renders_in_chromium(kinds.url, tmp_path, budget_ms=4000)    # the page is drawn within 3 s
    assert kinds.wait().request == requested          # loading the page moves no control
