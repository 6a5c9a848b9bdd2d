"""One writer per results folder: two real ``cedo run`` processes on one folder, a SIGKILLed
holder followed by a resume, a report read while a run writes, the snapshot's isolation."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from kinematics.errors import InputError
from moo.search.archive import ARCHIVE, Archive, read_snapshot
from moo.search.lock import LOCK, FolderInUse, FolderLock
from tests.moo.trust_files import cli, env, one_line_error, start, study_file


def _wait_for(predicate, proc, what: str, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return
        if proc.poll() is not None:
            pytest.fail(f"the run ended before {what}: {proc.communicate()}")
        time.sleep(0.02)
    pytest.fail(f"timed out waiting for {what}")


def _holder(out) -> int | None:
    try:
        return json.loads((out / LOCK).read_text()).get("pid")
    except (OSError, ValueError):
        return None


def _count(out) -> int:
    try:
        return len(read_snapshot(out / ARCHIVE).evaluations)
    except Exception:        # not created yet
        return 0


def test_a_second_writer_is_refused_naming_the_first_and_a_report_reads_meanwhile(tmp_path):
    slow = study_file(tmp_path, sleep=0.5)
    out = tmp_path / "same"
    first = start("run", str(slow), "--quick", "--n-gen", "3", "--seed", "4", "--n-jobs", "1", "--no-progress",
                  "--out", str(out))
    try:
        _wait_for(lambda: _holder(out) == first.pid, first, "the first run locks its folder")
        second = cli("run", str(slow), "--quick", "--seed", "5", "--n-jobs", "1", "--no-progress", "--out", str(out))
        assert first.poll() is None, "the first run ended too soon for this test"
        assert second.returncode == 2
        one_line_error(second.stderr, str(first.pid), "--out")
        # A reader takes no lock: the report of what is archived so far, while the run writes.
        _wait_for(lambda: _count(out) >= 2, first, "two evaluations")
        report = cli("report", str(out))
        assert report.returncode == 0, report.stderr
        assert (out / "report.html").stat().st_size > 10_000
        running = first.poll() is None
        stdout, stderr = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    assert first.returncode == 0, stderr
    assert running or _count(out) > 2
    snapshot = read_snapshot(out / ARCHIVE)
    assert snapshot.meta["seed"] == 4                    # the second run wrote nothing: not its seed
    assert all(r["generation"] <= 3 for r in snapshot.evaluations)
    assert (out / LOCK).read_text() == ""                # released: it names nobody


def test_a_sigkilled_holder_leaves_no_stale_lock(tmp_path):
    slow = study_file(tmp_path, sleep=0.3)
    out = tmp_path / "killed"
    proc = start("run", str(slow), "--quick", "--n-jobs", "1", "--no-progress", "--out", str(out))
    try:
        _wait_for(lambda: _count(out) >= 2, proc, "two evaluations")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)         # the run and its workers
        proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    assert _holder(out) == proc.pid                  # the file still names the dead run...
    done = cli("resume", str(out), "--study", str(slow), "--n-jobs", "1", "--no-progress")
    assert done.returncode == 0, done.stderr         # ...but nobody holds it
    assert (out / "front.csv").is_file()


def test_the_lock_in_one_process(tmp_path):
    out = tmp_path / "f"
    with FolderLock(out, "test") as lock:
        assert json.loads((out / LOCK).read_text())["pid"] == os.getpid()
        with FolderLock(out, "nested"):              # re-entrant in its own process
            pass
        assert lock._key is not None
    code = ("import sys; from moo.search.lock import FolderLock\n"
            f"FolderLock({str(out)!r}, 'other').acquire(); print('locked'); sys.stdout.flush(); sys.stdin.read()")
    other = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                             env=env())
    try:
        assert other.stdout.readline().strip() == "locked"
        with pytest.raises(FolderInUse, match=f"process {other.pid}") as err:
            FolderLock(out).acquire()
        assert err.value.pid == other.pid
    finally:
        other.communicate("")
    with FolderLock(out):                            # free again once it ended
        pass
    with pytest.raises(InputError, match="no such folder"):
        FolderLock(tmp_path / "nowhere", create=False).acquire()


def test_a_snapshot_sees_committed_rows_only_and_does_not_wait(tmp_path):
    path = tmp_path / ARCHIVE
    with Archive(path) as archive:
        archive.set_meta(seed=1)
        archive.checkpoint(1, [[0.0]], [[1.0]], 1, 0.1)
        writer = sqlite3.connect(path, timeout=0.1)
        writer.execute("BEGIN IMMEDIATE")            # a writer in the middle of its transaction
        writer.execute("INSERT INTO generations (generation, X, F, n_evaluations, seconds, created) "
                       "VALUES (2, '[]', '[]', 0, 0, 0)")
        t0 = time.perf_counter()
        snapshot = read_snapshot(path)
        assert time.perf_counter() - t0 < 5
        assert [g["generation"] for g in snapshot.generations] == [1]
        writer.rollback()
        writer.close()
