"""A folder cedo cannot write (issue 26, item 6): an immutable folder, file or ``plots/``, and a
read-only mount, as ``--out`` of a run and as the folder of ``cedo report``. Each is one line on
stderr naming the path cedo could not write, and exit 2: never a traceback, never a temporary
file left behind.

The tests run as root, whom permission bits do not stop, so they use what stops root too:
``chattr +i`` (the immutable attribute, where the filesystem has it) and a tmpfs mounted
read-only in a mount namespace of the test's own (``unshare -m``, so nothing is mounted on the
machine itself). Each skips, saying why, where that is not to be had.
"""

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from moo.cli import main
from tests.moo.trust_files import ROOT, one_line_error, quick_run

_NO_WRITE = "report a copy of it made where you may write"


@contextlib.contextmanager
def immutable(path: Path):
    """``path`` with the immutable attribute for the block (skip where chattr cannot set it)."""
    if shutil.which("chattr") is None:
        pytest.skip("chattr (e2fsprogs) is not installed: no immutable folder to test with")
    done = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"chattr +i does not work here ({done.stderr.strip()}): the filesystem has no "
                    "immutable attribute, or we may not set it")
    try:
        yield path
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=True)


def _state(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None for p in folder.rglob("*")}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A user's study file and the results folder of its quick run (made once)."""
    root = tmp_path_factory.mktemp("unwritable")
    tiny, out = quick_run(root)
    (out / ".cedo.lock").unlink(missing_ok=True)
    return tiny, out


@pytest.mark.parametrize(("frozen", "named"), [(".", "report.html"), ("plots", "plots/objectives.png"),
                                               ("report.html", "report.html")])
def test_report_of_a_folder_it_cannot_write_is_one_line(run, tmp_path, capsys, frozen, named):
    _, out = run
    folder = tmp_path / "received"
    shutil.copytree(out, folder)
    before = _state(folder)
    with immutable(folder / frozen):
        assert main(["report", str(folder)]) == 2
    line = one_line_error(capsys.readouterr().err, str(folder), _NO_WRITE)
    assert "Operation not permitted" in line and (str(folder / named) in line or frozen == "."), line
    assert _state(folder) == before                    # no temporary file left, nothing half-written


@pytest.mark.parametrize("where", ["new folder inside", "the folder itself"])
def test_out_in_an_immutable_folder_is_one_line(run, tmp_path, capsys, where):
    tiny, _ = run
    frozen = tmp_path / "frozen"
    frozen.mkdir()
    out = frozen / "run" if where == "new folder inside" else frozen
    with immutable(frozen):
        assert main(["run", str(tiny), "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 2
    line = one_line_error(capsys.readouterr().err, str(frozen))
    assert "Operation not permitted" in line, line
    assert list(frozen.iterdir()) == []


def _in_a_read_only_mount(tmp_path: Path, setup: str, command: list[str]) -> subprocess.CompletedProcess:
    """``command`` run where ``tmp_path/mnt`` is a tmpfs that ``setup`` (shell, $M the mount) filled
    and that is then remounted read-only, all in a mount namespace of its own."""
    if shutil.which("unshare") is None:
        pytest.skip("unshare (util-linux) is not installed: no read-only mount to test with")
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount -t tmpfs tmpfs {tmp_path}"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot mount in a mount namespace of our own ({probe.stderr.strip()}): "
                    "a read-only mount needs CAP_SYS_ADMIN")
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    script = (f'M={mnt}; mount -t tmpfs -o size=64m tmpfs "$M" && {setup} && mount -o remount,ro "$M" '
              '&& exec "$@"')
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(["unshare", "-m", "sh", "-c", script, "sh", *command], capture_output=True, text=True,
                          env=env, timeout=600)


def test_report_on_a_read_only_mount_is_one_line(run, tmp_path):
    """A folder on read-only media is read (the archive opens read-only) and then refused with
    one line, the path it could not write, and what to do."""
    _, out = run
    done = _in_a_read_only_mount(tmp_path, f'cp -a {out} "$M/run"',
                                 [sys.executable, "-m", "moo.cli", "report", str(tmp_path / "mnt" / "run")])
    assert done.returncode == 2, done.stderr
    line = one_line_error(done.stderr, str(tmp_path / "mnt" / "run"), "Read-only file system", _NO_WRITE)
    assert "/plots/" in line or "report.html" in line, line


def test_out_on_a_read_only_mount_is_one_line(run, tmp_path):
    tiny, _ = run
    done = _in_a_read_only_mount(tmp_path, "true",
                                 [sys.executable, "-m", "moo.cli", "run", str(tiny), "--quick", "--out",
                                  str(tmp_path / "mnt" / "run"), "--n-jobs", "1", "--no-progress"])
    assert done.returncode == 2, done.stderr
    line = one_line_error(done.stderr, str(tmp_path / "mnt" / "run"), "Read-only file system")
    assert line
