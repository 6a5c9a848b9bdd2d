"""One writer per results folder: an exclusive OS lock held by a run or a resume.

A writer (``moo.search.run.run_study`` with a folder, ``moo.search.run.resume``, ``cedo run``, ``cedo resume``)
holds ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``out/.cedo.lock`` for its whole life and writes its
PID, host, command and start time into the file. The operating system releases a flock when the
process dies, however it dies, so a SIGKILLed run leaves no stale lock: the file may still
name it, but nobody holds it. A second writer gets :class:`FolderInUse` (an ``InputError``)
naming the holder. Readers (``cedo report``, the archive's snapshot) take no lock: SQLite's WAL
gives them a consistent snapshot while the writer goes on.

The lock is re-entrant within one process (a ``cedo run`` holds it, and ``run_study`` inside
takes it again): a flock belongs to an open file, and a second open of the same file in the
same process would refuse its own holder.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import sys
import threading
import time
from pathlib import Path

from kinematics.errors import InputError, fail

from ..folder import check_folder, open_lock

LOCK = ".cedo.lock"        # the lock file's name in a results folder

_held: dict[Path, list] = {}       # resolved folder -> [fd, depth], the locks this process holds
_guard = threading.Lock()


class FolderInUse(InputError):
    """Another process writes into this results folder; ``pid`` is the holder's (None if unknown)."""

    def __init__(self, message: str, pid: int | None) -> None:
        super().__init__(message)
        self.pid = pid


def _holder(path: Path) -> dict:
    """What the holder wrote into the lock file; it writes right after it locks, so wait a moment."""
    for _ in range(20):
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
            try:
                raw = os.read(fd, 65536)
            finally:
                os.close(fd)
            info = json.loads(raw.decode("utf-8", "replace") or "null")
        except (OSError, ValueError, RecursionError):
            info = None
        if isinstance(info, dict) and "pid" in info:
            return info
        time.sleep(0.05)
    return {}


class FolderLock:
    """The exclusive lock on a results folder; a context manager.

    Parameters
    ----------
    folder : the results folder
    command : what the holder is doing, written into the lock file (e.g. "cedo run office")
    create : make the folder if it is missing (a run); otherwise a missing folder is an error
        (a resume)
    """

    def __init__(self, folder: str | Path, command: str | None = None, *, create: bool = True) -> None:
        self.folder = Path(folder)
        self.command = command if command is not None else " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])
        self.create = create
        self._key: Path | None = None

    def acquire(self) -> FolderLock:
        """Take the lock or raise :class:`FolderInUse` at once (never waits)."""
        folder = self.folder
        if folder.exists() and not folder.is_dir():
            raise fail("out", str(folder), "expected a folder (it exists and is a file)")
        if not folder.is_dir():
            if not self.create:
                raise fail("results folder", str(folder), "no such folder")
            folder.mkdir(parents=True, exist_ok=True)
        key = folder.resolve()
        with _guard:
            if key in _held:
                _held[key][1] += 1
                self._key = key
                return self
            path = key / LOCK
            check_folder(key)                         # no link where cedo writes its own files
            fd = open_lock(path)                      # O_NOFOLLOW; not inherited by workers (PEP 446)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                info = _holder(path)
                pid = info.get("pid") if isinstance(info.get("pid"), int) else None
                who = (f"process {pid}" + (f" on {str(info['host'])[:100]}" if info.get("host") else "")
                       + (f" ({str(info['command'])[:200]!r}, since {str(info.get('started'))[:40]})"
                          if info.get("command") else "")
                       if pid is not None else "another process")
                raise FolderInUse(f"results folder={str(folder)!r}: is being written by {who}: wait for it to "
                                  "end, or choose another folder with --out", pid) from None
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                                     "started": time.strftime("%Y-%m-%d %H:%M:%S")}).encode())
            os.fsync(fd)
            _held[key] = [fd, 1]
            self._key = key
        return self

    def release(self) -> None:
        """Give the lock up (the outermost release of this process unlocks the file)."""
        if self._key is None:
            return
        with _guard:
            entry = _held.get(self._key)
            if entry is not None:
                entry[1] -= 1
                if entry[1] == 0:
                    del _held[self._key]
                    os.ftruncate(entry[0], 0)      # nobody holds it now: do not name a finished process
                    fcntl.flock(entry[0], fcntl.LOCK_UN)
                    os.close(entry[0])
        self._key = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
