"""Ctrl-C (SIGINT) and SIGTERM stop a run cleanly: what completed is committed, the message
names the resume command, the exit status is 130 or 143, the workers go, no traceback; and
``cedo resume`` then reaches the front of an undisturbed run."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kinematics.errors import InputError
from moo.search.archive import ARCHIVE, Archive, read_snapshot
from moo.search.run import run_study
from tests.moo.fault_studies import SLOW

ROOT = Path(__file__).resolve().parents[2]
REF = "tests.moo.fault_studies:SLOW"
SETTINGS = ("--seed", "3", "--pop-size", "6", "--n-gen", "3", "--n-jobs", "2")


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    out = tmp_path_factory.mktemp("undisturbed")
    run_study(SLOW, seed=3, pop_size=6, n_gen=3, n_jobs=2, out=out)
    return (out / "front.csv").read_text()


def _children(pid: int) -> set:
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        found.update(int(c) for c in (task / "children").read_text().split())
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_stops_cleanly_and_resumes_to_the_same_front(tmp_path, undisturbed, signum, status):
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "moo.cli", "run", REF, *SETTINGS, "--out", str(out)], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline, count = time.time() + 120, 0
    while time.time() < deadline and proc.poll() is None and count < 3:
        if (out / ARCHIVE).exists():
            try:
                count = len(read_snapshot(out / ARCHIVE).evaluations)
            except InputError:       # the archive is being created: not yet a whole archive
                count = 0
        time.sleep(0.02)
    assert proc.poll() is None and count >= 3, "the run ended before it could be interrupted"
    workers = _children(proc.pid)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)

    assert proc.returncode == status, stderr
    assert "Traceback" not in stderr
    found = re.search(rf"^interrupted: (\d+) evaluations are in {re.escape(str(out))}; "
                      rf"run 'cedo resume {re.escape(str(out))}' to continue$", stderr, re.MULTILINE)
    assert found, stderr
    with Archive(out / ARCHIVE) as a:                               # readable, and holds what it says
        assert a.count() == int(found.group(1)) >= 3
        assert [(e["kind"], e["detail"]) for e in a.events()] == [("interrupted", signal.Signals(signum).name)]
    assert not (out / "front.csv").exists()
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.05)
    assert workers and not any(_alive(p) for p in workers)          # the loky workers are gone

    done = subprocess.run([sys.executable, "-m", "moo.cli", "resume", str(out), "--study", REF, "--n-jobs", "2"],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "front.csv").read_text() == undisturbed
    assert f"interrupted 1 time ({signal.Signals(signum).name}) and resumed" in done.stdout
