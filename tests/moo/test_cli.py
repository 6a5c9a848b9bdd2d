"""The ``cedo`` command line: version, pictures, studies by name and by file, run, resume,
report, plan (with an operator and its replay), the dask backend, one-line errors with exit 2."""

import json
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from moo.cli import DEFAULT_STUDY, main, version
from moo.report.decision import span_lines
from moo.search.loader import builtin_studies
from moo.search.results import result_from_archive
from tests.moo.trust_files import study_file

ROOT = Path(__file__).resolve().parents[2]
PNG = b"\x89PNG\r\n\x1a\n"
ROBOT = "RRR(20,10,20)"       # trapped at a local minimum at the centre of rrr_layout's space


def run(*args, cwd=None, timeout=60, stdin=None):
    return subprocess.run([sys.executable, "-m", "moo.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd or ROOT, input=stdin)


def assert_one_line_error(stderr: str, *needles: str) -> None:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), stderr
    assert "Traceback" not in stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def user_file(folder: Path, name: str = "tiny.py", body: str = "pass") -> Path:
    """A user's study file (``tests/moo/trust_files.py``) whose scene builder starts with ``body``."""
    return study_file(folder, name, body=body, quick=(4, 1))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return user_file(tmp_path_factory.mktemp("user"))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    """``cedo run rrr_layout --quick`` on one worker, shared by the run/resume/report tests."""
    out = tmp_path_factory.mktemp("rrr") / "run"
    assert main(["run", "rrr_layout", "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    return out


# --------------------------------------------------------------------------- basics
def test_version():
    out = run("--version")
    assert out.returncode == 0
    assert out.stdout.strip() == f"cedo {version()}"
    assert version()[0].isdigit()


def test_show_writes_pictures(tmp_path):
    assert main(["show", "--out", str(tmp_path), "--mannequin", "F5", "M95"]) == 0
    for name in ("mannequins.png", "rrr.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == PNG and len(data) > 20_000


@pytest.mark.parametrize("args, needle", [
    (["show", "--mannequin", "X7"], "X7"),
    (["frobnicate"], "frobnicate"),
    (["show", "--colour"], "--colour"),
])
def test_errors_are_one_line_with_status_2(tmp_path, args, needle):
    out = run(*args, *([] if args[0] != "show" else ["--out", str(tmp_path / "o")]))
    assert out.returncode == 2
    assert_one_line_error(out.stderr, needle)


def test_show_into_a_file_is_an_error(tmp_path):
    target = tmp_path / "file.png"
    target.write_bytes(b"x")
    out = run("show", "--out", str(target))
    assert out.returncode == 2 and out.stderr.startswith("error: out=")


def test_list_shows_the_studies_that_define_one():
    out = run("list")
    assert out.returncode == 0, out.stderr
    names = [line.split()[0] for line in out.stdout.splitlines()]
    assert "rrr_layout" in names and DEFAULT_STUDY in names
    assert "rrr_paper" not in names        # a demonstration script without STUDY
    line = next(t for t in out.stdout.splitlines() if t.startswith("rrr_layout"))
    assert "RRR robots" in line            # its one-line description
    assert set(names) == set(builtin_studies())


# --------------------------------------------------------------------------- run, resume, report
def test_run_writes_the_results_folder(quick_run, capsys):
    for name in ("front.csv", "study.json", "evaluations.sqlite", "report.html"):
        assert (quick_run / name).is_file(), name
    assert (quick_run / "plots" / "objectives.png").read_bytes()[:8] == PNG
    doc = json.loads((quick_run / "study.json").read_text())
    assert doc["config"]["pop_size"] == 6 and doc["config"]["n_gen"] == 2        # the study's quick
    assert doc["config"]["study_ref"] == "studies.rrr_layout:STUDY" and doc["seed"] == 1
    lines = (quick_run / "front.csv").read_text().splitlines()
    assert lines[0].startswith("id,triangle_1_x,triangle_2_x,block_y,accessibility") and len(lines) >= 2


def test_running_again_into_the_same_folder_is_an_error(quick_run, capsys):
    before = (quick_run / "front.csv").read_text()
    assert main(["run", "rrr_layout", "--quick", "--out", str(quick_run), "--n-jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert_one_line_error(err, "already holds a run", "--out", "cedo resume")
    assert (quick_run / "front.csv").read_text() == before


def test_resume_a_killed_run_gives_the_same_front(quick_run, tmp_path, capsys):
    out = tmp_path / "killed"
    shutil.copytree(quick_run, out)
    with sqlite3.connect(out / "evaluations.sqlite") as db:       # as if killed during generation 2
        n = db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
        db.execute("DELETE FROM evaluations WHERE id > 8")
    for name in ("front.csv", "study.json", "report.html"):
        (out / name).unlink()
    assert n > 8
    assert main(["resume", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert (out / "front.csv").read_text() == (quick_run / "front.csv").read_text()
    assert (out / "report.html").is_file()
    assert "front.csv" in printed and "report.html" in printed and "hypervolume" in printed


def test_report_rebuilds_the_report(quick_run, tmp_path, capsys):
    out = tmp_path / "again"
    shutil.copytree(quick_run, out)
    (out / "report.html").unlink()
    shutil.rmtree(out / "plots")
    assert main(["report", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out / "report.html")
    assert (out / "report.html").stat().st_size > 10_000 and (out / "plots" / "parallel.png").is_file()


def test_run_with_another_algorithm_records_and_reports_it(tiny, tmp_path):
    out = tmp_path / "age"
    assert main(["run", str(tiny), "--quick", "--out", str(out), "--n-jobs", "1", "--algorithm", "agemoea2"]) == 0
    assert json.loads((out / "study.json").read_text())["config"]["algorithm"] == "agemoea2"
    assert "<th>search</th><td>AGE-MOEA2, population 4, " in (out / "report.html").read_text()


def test_a_user_study_file_by_path_on_two_workers(tiny, tmp_path, capsys):
    out = tmp_path / "tiny_run"
    assert main(["run", str(tiny), "--quick", "--out", str(out), "--n-jobs", "2", "--seed", "4"]) == 0
    printed = capsys.readouterr().out
    assert "front: " in printed and str(out / "front.csv") in printed
    assert "\naccommodation: people accommodated (every task reached): best design " in printed
    spans = span_lines(result_from_archive(None, out))       # what works for everyone, read back
    assert f"\nfor everyone: {spans[0]}\n" in printed and all(f"\n  {line}\n" in printed for line in spans[1:])
    doc = json.loads((out / "study.json").read_text())
    assert doc["study"] == "tiny" and doc["seed"] == 4 and doc["config"]["pop_size"] == 4
    assert doc["config"]["study_ref"] == f"{tiny.resolve()}:STUDY"
    assert (out / "front.csv").read_text().startswith("id,triangle_x,accessibility,fatigue")
    # The same front on one worker, and its folder reports from the file it names.
    one = tmp_path / "one"
    assert main(["run", str(tiny), "--quick", "--out", str(one), "--n-jobs", "1", "--seed", "4"]) == 0
    assert (one / "front.csv").read_text() == (out / "front.csv").read_text()
    assert main(["report", str(one)]) == 0


def test_default_results_folder_and_options(tiny, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(tiny), "--pop-size", "3", "--n-gen", "1", "--n-jobs", "1", "--progress"]) == 0
    captured = capsys.readouterr()
    doc = json.loads((tmp_path / "results" / "tiny" / "study.json").read_text())
    assert doc["config"]["pop_size"] == 3 and doc["config"]["n_gen"] == 1
    assert "generations" in captured.err and "evaluations" in captured.err     # the progress bars
    assert main(["run", str(tiny), "--n-jobs", "1"]) == 2
    assert_one_line_error(capsys.readouterr().err, "results/tiny", "--out", "cedo resume results/tiny")


def test_study_script_runs_as_a_module(tmp_path):
    # a --quick run is ~20 s warm; the bound only catches a hang (a loaded 2-core CI took > 120 s)
    out = tmp_path / "script"
    done = subprocess.run([sys.executable, "-m", "studies.rrr_layout", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert (out / "front.csv").is_file() and (out / "report.html").is_file()
    assert "hypervolume" in done.stdout
    assert json.loads((out / "study.json").read_text())["config"]["study_ref"] == "studies.rrr_layout:STUDY"
    bad = subprocess.run([sys.executable, "-m", "studies.rrr_layout", "--pop-size", "0"],
                         capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert bad.returncode == 2
    assert_one_line_error(bad.stderr, "--pop-size")


def test_the_dask_backend_gives_the_same_front(tiny, tmp_path, capsys):
    from distributed import LocalCluster

    loky = tmp_path / "loky"
    assert main(["run", str(tiny), "--quick", "--out", str(loky), "--n-jobs", "1"]) == 0
    out = tmp_path / "dask"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert main(["run", str(tiny), "--quick", "--out", str(out), "--backend", "dask",
                     "--scheduler", cluster.scheduler_address]) == 0
    assert (out / "front.csv").read_text() == (loky / "front.csv").read_text()


def test_dask_missing_says_how_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)       # import distributed fails
    assert main(["run", "rrr_layout", "--out", str(tmp_path / "d"), "--backend", "dask",
                 "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert_one_line_error(capsys.readouterr().err, 'pip install "cedo[dask]"')


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kind", ["no_study", "raises_on_import", "missing", "unknown_name", "build_scene_raises"])
def test_bad_studies_are_one_line_errors(kind, tmp_path):
    if kind == "no_study":
        (tmp_path / "s.py").write_text("x = 1\n")
        args, needles = ["run", "s.py"], ["does not define", "STUDY"]
    elif kind == "raises_on_import":
        (tmp_path / "s.py").write_text("raise RuntimeError('the CAD export is missing')\n")
        args, needles = ["run", "s.py"], ["RuntimeError", "the CAD export is missing"]
    elif kind == "missing":
        args, needles = ["run", "nowhere.py"], ["nowhere.py", "no such file"]
    elif kind == "unknown_name":
        args, needles = ["run", "no_such_study"], ["no_such_study", "rrr_layout"]
    else:
        user_file(tmp_path, "s.py", body="raise RuntimeError('no scene today')")
        args, needles = ["run", "s.py", "--quick", "--n-jobs", "1"], ["build_scene=layout", "no scene today"]
    out = run(*args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert out.returncode == 2
    assert_one_line_error(out.stderr, *needles)


def test_a_scene_builder_that_raises_in_plan(tmp_path):
    path = user_file(tmp_path, "s.py", body="raise RuntimeError('no scene today')")
    out = run("plan", str(path), "--out", str(tmp_path / "p"))
    assert out.returncode == 2
    assert_one_line_error(out.stderr, "build_scene=layout", "no scene today")


@pytest.mark.parametrize("args, needles", [
    (["run", "rrr_layout", "--seed", "-1"], ["--seed", "-1"]),
    (["run", "rrr_layout", "--pop-size", "0"], ["--pop-size", "0"]),
    (["run", "rrr_layout", "--n-jobs", "0"], ["--n-jobs"]),
    (["run", "rrr_layout", "--algorithm", "cmaes"], ["--algorithm", "cmaes", "smsemoa"]),
    (["run", "rrr_paper"], ["rrr_paper", "STUDY"]),
    (["run", "rrr_layout", "--backend", "dask"], ["--scheduler"]),
    (["resume", "nowhere"], ["nowhere", "no such folder"]),
    (["report", "nowhere"], ["nowhere", "no such folder"]),
    (["report", "."], ["evaluations.sqlite"]),
    (["plan", "rrr_layout", "--design", "nope=1"], ["nope", "triangle_1_x"]),
    (["plan", "rrr_layout", "--design", "triangle_1_x=9"], ["triangle_1_x", "[-0.45, 0.45]"]),
    (["plan", "rrr_layout", "--design", "triangle_1_x"], ["NAME=VALUE"]),
    (["plan", "rrr_layout", "--design", "triangle_1_x=wide"], ["triangle_1_x", "number"]),
    (["plan", "rrr_layout", "--mannequin", "F5"], ["mannequin='F5'", ROBOT]),
    (["plan", "rrr_layout", "--task", "fly"], ["task='fly'", "reach_destination"]),
    (["plan", "rrr_layout", "--seed", "-3"], ["--seed"]),
    (["plan", "rrr_layout", "--replay", "no_log.json"], ["no_log.json", "no such file"]),
    (["plan", "rrr_layout", "--interactive", "--replay", "x.json"], ["--interactive"]),
])
def test_bad_input_is_one_line_with_status_2(args, needles, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = [*args, "--out", str(tmp_path / "o")] if args[0] in ("run", "plan") else args
    try:
        code = main(argv)
    except SystemExit as exc:       # argparse's errors, through cedo's one-line parser
        code = exc.code
    assert code == 2
    assert_one_line_error(capsys.readouterr().err, *needles)


# --------------------------------------------------------------------------- plan
def test_plan_one_design_writes_a_picture(tmp_path, capsys):
    out = tmp_path / "plan"
    assert main(["plan", "rrr_layout", "--design", "triangle_1_x=0.1", "--mannequin", ROBOT, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "triangle_1_x=0.1," in printed and "triangle_2_x=0," in printed      # the others at the centre
    lines = [t for t in printed.splitlines() if "status=" in t]
    assert len(lines) == 1 and lines[0].startswith(f"{ROBOT} / reach_destination: status=")
    assert "steps=" in lines[0] and "distance=" in lines[0] and "interventions=" in lines[0]
    pictures = list(out.glob("*.png"))
    assert len(pictures) == 1 and pictures[0].read_bytes()[:8] == PNG and pictures[0].stat().st_size > 20_000


def _statuses(stdout: str) -> list[str]:
    return [t for t in stdout.splitlines() if "status=" in t]


@pytest.mark.parametrize("answers", ["abort\n", "step 0.1\nnonsense\njoint 2 0.3\nauto\n"])
def test_plan_with_an_operator_and_its_replay(answers, tmp_path):
    out = tmp_path / "live"
    live = run("plan", "rrr_layout", "--mannequin", ROBOT, "--out", str(out), "--interactive", stdin=answers)
    assert live.returncode == 0, live.stderr
    assert "local minimum at step" in live.stderr and "commands:" in live.stderr     # the dialogue
    log = json.loads((out / "operator_log.json").read_text())
    decisions = [d["decision"] for d in log["decisions"]]
    assert decisions[0] == answers.split("\n")[0] and "nonsense" not in decisions
    assert list((out / "operator").rglob("local_minimum_step*.png"))
    replay = run("plan", "rrr_layout", "--mannequin", ROBOT, "--out", str(tmp_path / "replay"),
                 "--replay", str(out / "operator_log.json"))
    assert replay.returncode == 0, replay.stderr
    assert _statuses(replay.stdout) == _statuses(live.stdout) and len(_statuses(live.stdout)) == 1
    if answers == "abort\n":
        assert "status=aborted" in _statuses(live.stdout)[0]


def test_a_replay_of_another_plan_diverges(tmp_path):
    log = tmp_path / "log.json"
    log.write_text(json.dumps({"format": "cedo-operator-log/1",
                               "decisions": [{"step": 999, "distance": 0.1, "decision": "abort"}]}))
    out = run("plan", "rrr_layout", "--mannequin", ROBOT, "--out", str(tmp_path / "p"), "--replay", str(log))
    assert out.returncode == 2
    assert_one_line_error(out.stderr, "replay log", "diverged")
