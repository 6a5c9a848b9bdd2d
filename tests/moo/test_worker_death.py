"""A loky worker that dies mid-run (SIGKILL, as the OOM killer sends): its designs are evaluated
again on a fresh pool, the event is archived and reported, the front does not change; past the
retry limit the run stops with one line that says how to resume, exit 2."""

import json
import os
import subprocess
import sys
from pathlib import Path

from moo.search.archive import ARCHIVE, Archive
from moo.search.loader import load_study
from moo.search.run import run_study
from tests.moo.fault_studies import MARKER, write_killing_study
from tests.moo.small_study import STUDY

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = dict(seed=3, pop_size=6, n_gen=3)


def cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "moo.cli", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)


def test_a_worker_killed_once_costs_nothing_but_time(tmp_path):
    study = load_study(str(write_killing_study(tmp_path)))
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    run_study(study, n_jobs=2, out=killed, **SETTINGS)
    assert (tmp_path / MARKER).exists()                    # the marker: a worker really was killed
    run_study(STUDY, n_jobs=2, out=whole, **SETTINGS)
    assert (killed / "front.csv").read_text() == (whole / "front.csv").read_text()

    with Archive(killed / ARCHIVE) as a:
        events, rows = a.events(), a.evaluations()
    with Archive(whole / ARCHIVE) as a:
        assert {r["x_key"] for r in rows} == {r["x_key"] for r in a.evaluations()}   # none lost, none extra
    assert len(events) == 1
    event = events[0]
    assert event["kind"] == "worker_died" and event["detail"] == "SIGKILL" and event["generation"] == 1
    assert 1 <= event["n_designs"] <= SETTINGS["pop_size"]
    line = f"1 worker died (SIGKILL); {event['n_designs']} design{'s' if event['n_designs'] > 1 else ''} re-evaluated"
    doc = json.loads((killed / "study.json").read_text())
    assert doc["incidents"] == [line] and doc["events"][0]["detail"] == "SIGKILL"


def test_past_the_limit_the_run_stops_with_the_resume_command(tmp_path):
    path = write_killing_study(tmp_path, always=True)
    out = tmp_path / "out"
    proc = cli("run", str(path), "--quick", "--n-jobs", "2", "--max-worker-restarts", "1", "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: a worker died 2 times (SIGKILL), more than max_worker_restarts=1 allows")
    assert lines[0].endswith(f"run 'cedo resume {out}' to continue")
    assert "that killed a worker of their own archived as failed" in lines[0]
    with Archive(out / ARCHIVE) as a:
        events = a.events()
        failures = a.failures()
        assert a.count() == 0
    assert [(e["kind"], e["detail"]) for e in events] == [("worker_died", "SIGKILL")] * 2
    # each design that killed its worker alone is set aside as failed: a resume moves past it (issue 26)
    assert failures and all(f["message"].startswith("WorkerDied: ") for f in failures)
    assert [e["n_designs"] for e in events][1] == 0           # the last death: nothing was retried


def test_the_retry_limit_is_checked():
    proc = cli("run", "tests.moo.small_study:STUDY", "--max-worker-restarts", "-1")
    assert proc.returncode == 2 and proc.stderr.startswith("error: argument --max-worker-restarts")
