"""Writing into a results folder that may have come from anyone.

A results folder is data, and hostile (DESIGN.md): a received one may hold a symlink where cedo
expects its own file (``report.html -> ~/.bashrc``), or a ``plots`` link to a folder elsewhere.
Every file cedo writes into a results folder goes through :func:`write_file` or
:func:`open_for_write`:

* the folder is resolved once; each component below it is opened with ``O_NOFOLLOW`` (a
  directory with ``O_DIRECTORY``), so a symlink anywhere on the way is refused, never followed;
* the data go to a temporary file made in the same directory with ``O_CREAT | O_EXCL |
  O_NOFOLLOW``, which is then renamed over the target (``os.replace`` replaces a link itself,
  it never writes through one): a reader sees the old file or the new one, never half of one.

:func:`check_folder` refuses, with one line naming the path, a folder where any entry cedo
writes (``ENTRIES``, and everything in ``plots/``) is a symlink or not a regular file (a
directory where a directory is expected). :func:`check_out` is the rule for ``--out``: a new
folder, or one that holds a cedo archive, and never ``/``, the home folder or a system path.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path

from kinematics.errors import InputError

ARCHIVE = "evaluations.sqlite"         # moo.search.archive.ARCHIVE (repeated: this module imports nothing of moo)
LOCK = ".cedo.lock"                    # moo.search.lock.LOCK
# What cedo writes into a results folder: files, and the folders it makes (plots/, operator/).
FILES = ("report.html", "study.json", "front.csv", LOCK, ARCHIVE, ARCHIVE + "-wal", ARCHIVE + "-shm",
         ARCHIVE + "-journal")
FOLDERS = ("plots", "operator")
# No results folder there: the filesystem's root and the system's own folders.
SYSTEM = ("/", "/bin", "/boot", "/dev", "/etc", "/lib", "/lib32", "/lib64", "/libx32", "/opt", "/proc", "/root",
          "/run", "/sbin", "/srv", "/sys", "/usr", "/var", "/tmp", "/home", "/mnt", "/media", "/snap")

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC


class UnsafePath(InputError):
    """A path in a results folder that cedo will not write through (a symlink, not a regular file)."""


def _refuse(path: Path, what: str) -> UnsafePath:
    return UnsafePath(f"results folder: {str(path)!r} {what}; cedo writes nothing through it (remove it, or "
                      "choose another folder)")


def _parts(rel: str | os.PathLike) -> list[str]:
    parts = [p for p in Path(rel).parts if p not in ("", ".")]
    if not parts or any(p == ".." or os.sep in p for p in parts) or Path(rel).is_absolute():
        raise InputError(f"results folder: {str(rel)!r} is not a name inside the folder")
    return parts


def root(folder: str | Path) -> Path:
    """The results folder, resolved once (it may itself be a link the user made: what is below it may not)."""
    return Path(folder).resolve()


def check_entry(path: Path, *, directory: bool = False) -> None:
    """Refuse ``path`` if it is a symlink, or exists and is not a regular file (a directory with
    ``directory``); a missing path is fine."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except NotADirectoryError:
        raise _refuse(path, "lies below something that is not a folder") from None
    if stat.S_ISLNK(st.st_mode):
        raise _refuse(path, "is a symbolic link")
    if directory and not stat.S_ISDIR(st.st_mode):
        raise _refuse(path, "is not a folder")
    if not directory and not stat.S_ISREG(st.st_mode):
        raise _refuse(path, "is not a regular file")


def check_folder(folder: str | Path) -> None:
    """Refuse a results folder where an entry cedo writes is a symlink or of the wrong kind: the
    files of ``FILES``, the folders of ``FOLDERS`` and everything in ``plots/``. The folder
    itself must be a folder (it may be missing)."""
    folder = Path(folder)
    if not folder.exists() and not folder.is_symlink():
        return
    if not folder.is_dir():
        raise _refuse(folder, "is not a folder")
    for name in FILES:
        check_entry(folder / name)
    for name in FOLDERS:
        check_entry(folder / name, directory=True)
    plots = folder / "plots"
    if plots.is_dir():
        for entry in plots.iterdir():
            check_entry(entry)


@contextlib.contextmanager
def _directory(folder: Path, parts: list[str], *, create: bool) -> Iterator[int]:
    """A descriptor of ``folder/parts...``, each component opened without following a link
    (made, with ``create``, when missing)."""
    if create:
        folder.mkdir(parents=True, exist_ok=True)     # the results folder itself: where the user said
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        for k, name in enumerate(parts):
            try:
                nxt = os.open(name, _DIR_FLAGS, dir_fd=fd)
            except FileNotFoundError:
                if not create:
                    raise
                with contextlib.suppress(FileExistsError), _named(folder.joinpath(*parts[:k + 1])):
                    os.mkdir(name, 0o755, dir_fd=fd)
                nxt = _open_dir(fd, name, folder.joinpath(*parts[:k + 1]))
            except OSError as exc:
                if exc.errno not in (errno.ELOOP, errno.ENOTDIR):
                    raise
                where = folder.joinpath(*parts[:k + 1])
                raise _refuse(where, "is a symbolic link" if os.path.islink(where) else "is not a folder") from None
            os.close(fd)
            fd = nxt
        yield fd
    finally:
        os.close(fd)


@contextlib.contextmanager
def _named(path: Path) -> Iterator[None]:
    """An OSError in the block names ``path``: a call relative to a directory descriptor names
    only the entry (``.report.html.3f2a.tmp``), which tells the user nothing. An immutable
    folder (EPERM), a read-only mount (EROFS) or a full disk then read ``error: DIR/report.html:
    Read-only file system``."""
    try:
        yield
    except OSError as exc:
        if exc.errno is None:
            raise
        raise OSError(exc.errno, exc.strerror, str(path)) from None


def _open_dir(fd: int, name: str, path: Path) -> int:
    try:
        return os.open(name, _DIR_FLAGS, dir_fd=fd)
    except OSError:
        raise _refuse(path, "is a symbolic link" if os.path.islink(path) else "is not a folder") from None


def make_dir(folder: str | Path, rel: str | os.PathLike) -> Path:
    """``folder/rel``, made if missing; a symlink or a file on the way is refused."""
    folder = root(folder)
    parts = _parts(rel)
    with _directory(folder, parts, create=True):
        pass
    return folder.joinpath(*parts)


@contextlib.contextmanager
def open_for_write(folder: str | Path, rel: str | os.PathLike, *, text: bool = False, fsync: bool = False,
                   encoding: str = "utf-8", newline: str | None = None) -> Iterator[io.IOBase]:
    """A file object writing ``folder/rel`` safely (see the module's docstring): a temporary
    file in the same directory, renamed over ``rel`` when the block ends without an error
    (removed if it raises). Missing folders on the way are made."""
    folder = root(folder)
    parts = _parts(rel)
    target = folder.joinpath(*parts)
    with _directory(folder, parts[:-1], create=True) as dfd:
        name = parts[-1]
        try:
            st = os.stat(name, dir_fd=dfd, follow_symlinks=False)
        except FileNotFoundError:
            st = None
        if st is not None and stat.S_ISLNK(st.st_mode):
            raise _refuse(target, "is a symbolic link")
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise _refuse(target, "is not a regular file")
        tmp = f".{name}.{secrets.token_hex(6)}.tmp"
        with _named(target):
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644, dir_fd=dfd)
        done = False
        try:
            with (os.fdopen(fd, "w", encoding=encoding, newline=newline) if text else os.fdopen(fd, "wb")) as fh:
                yield fh
                with _named(target):
                    fh.flush()
                    if fsync:
                        os.fsync(fh.fileno())
            with _named(target):
                os.replace(tmp, name, src_dir_fd=dfd, dst_dir_fd=dfd)
            done = True
        finally:
            if not done:
                with contextlib.suppress(OSError):
                    os.unlink(tmp, dir_fd=dfd)


def write_file(folder: str | Path, rel: str | os.PathLike, data: bytes | str, *, fsync: bool = False) -> Path:
    """Write ``data`` (text as UTF-8) to ``folder/rel`` safely; return the path."""
    with open_for_write(folder, rel, text=isinstance(data, str), fsync=fsync) as fh:
        fh.write(data)
    return root(folder).joinpath(*_parts(rel))


def write_path(path: str | Path, data: bytes | str, *, folder: str | Path | None = None) -> Path:
    """:func:`write_file` of a path, inside ``folder`` (default: the path's own folder)."""
    path = Path(path)
    base = Path(folder) if folder is not None else path.parent
    return write_file(base, os.path.relpath(root(path.parent) / path.name, root(base)), data)


def open_lock(path: str | Path) -> int:
    """A descriptor of a results folder's lock file (``O_RDWR | O_CREAT | O_NOFOLLOW``), which
    must be a regular file: never a link, whose target it would truncate."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP or os.path.islink(path):       # the lock file is a symlink
            raise _refuse(path, "is a symbolic link") from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise _refuse(path, "is not a regular file")
    return fd


# --------------------------------------------------------------------------- --out
def check_out(out: str | Path, *, archive_name: str = ARCHIVE) -> None:
    """Refuse an ``--out`` that is not cedo's to write: ``/``, the home folder, a system path, a
    file, or a non-empty folder that holds no cedo archive. A missing folder (made by the run),
    an empty one, or one with an archive (resumed into) are fine."""
    path = Path(out)
    resolved = path.resolve()
    home = Path.home().resolve()
    if str(resolved) in SYSTEM or resolved == home or resolved in home.parents:
        raise InputError(f"out={str(out)!r}: is {'the home folder' if resolved == home else 'a system folder'}; "
                         "a run writes into a folder of its own: choose one with --out (e.g. results/NAME)")
    for system in ("/proc", "/sys", "/dev", "/etc", "/boot", "/usr", "/bin", "/sbin", "/lib"):
        if resolved == Path(system) or Path(system) in resolved.parents:
            raise InputError(f"out={str(out)!r}: lies in the system folder {system}; choose another folder with --out")
    if path.is_symlink() and not path.exists():
        raise InputError(f"out={str(out)!r}: is a symbolic link to nothing; choose another folder with --out")
    if not path.exists():
        return
    if not path.is_dir():
        raise InputError(f"out={str(out)!r}: expected a folder (it exists and is not one)")
    try:
        entries = [e.name for e in path.iterdir()]
    except OSError as exc:
        raise InputError(f"out={str(out)!r}: cannot be read ({exc.strerror or exc})") from None
    if entries and archive_name not in entries and entries != [LOCK]:
        raise InputError(f"out={str(out)!r}: is a folder cedo did not make (it holds {len(entries)} entries and no "
                         f"{archive_name}); a run writes only into a new folder or one of its own: choose another "
                         "with --out")
