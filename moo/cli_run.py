"""The commands of the search and its results: ``cedo run``, ``cedo resume`` and ``cedo report``
(``moo.cli`` parses, then imports this module), and ``study_main``, the command
line of a study script."""

from __future__ import annotations

import argparse
import contextlib
import errno
import re
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from kinematics.errors import InputError, fail

from .cli import DEFAULT_STUDY, Parser, run_command, say
from .cli_options import add_run_options
from .folder import check_folder, check_out
from .report.decision import select_designs, span_lines
from .report.designs import knee_lines
from .report.display import rounded_check
from .report.noise import noise_band
from .report.outputs import write_plots_and_report
from .report.report import REPORT, report_from_folder
from .search.archive import ARCHIVE, Archive
from .search.faults import MAX_LISTED, describe_design, incident_lines, read_incidents
from .search.loader import resolve_study, study_for_folder, study_reference
from .search.lock import LOCK, FolderLock
from .search.problem import capped_n_jobs
from .search.results import StudyResult, accommodation_line, reach_rule
from .search.run import resume, run_study
from .search.schema import read_study_json
from .study import Study


def _progress(args: argparse.Namespace) -> bool:
    return sys.stderr.isatty() if args.progress is None else bool(args.progress)


def _log(args: argparse.Namespace) -> Any:
    """Without progress bars (``--no-progress``, or stderr not a terminal), plain lines on stdout,
    before the summary: one a generation, and a note when the kernels compile on a first run
    (stderr keeps to one ``error:`` line when a run stops)."""
    return None if _progress(args) else sys.stdout


@contextmanager
def _backend(args: argparse.Namespace) -> Iterator[str | None]:
    """The joblib backend to name to a run; for dask, "dask" while a client of the scheduler is
    open (``moo.search.problem.Evaluator`` runs it through ``joblib.parallel_config``)."""
    if args.backend != "dask":
        if args.scheduler is not None:
            raise fail("scheduler", args.scheduler, "is for --backend dask")
        yield args.backend
        return
    if args.scheduler is None:
        raise fail("backend", "dask", "needs --scheduler ADDR, the address of a running dask scheduler")
    try:
        import distributed
    except ModuleNotFoundError as exc:
        if exc.name not in ("dask", "distributed"):
            raise
        raise InputError('backend=\'dask\': dask is not installed: pip install "cedo[dask]"') from None
    if not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://[^\s/]+(:\d+)?/?|[A-Za-z0-9._-]+:\d+", args.scheduler):
        raise fail("scheduler", args.scheduler, "expected a scheduler's address, e.g. tcp://scheduler:8786")
    try:
        client = distributed.Client(args.scheduler, timeout="10s")
    except (OSError, ValueError, TypeError) as exc:     # no scheduler there (OSError / TimeoutError), a bad address
        raise fail("scheduler", args.scheduler, f"cannot connect: {exc}") from None
    with client:
        yield "dask"


def _fresh_out(out: Path) -> None:
    """An error before anything starts if ``out`` already holds a run."""
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "expected a folder (it exists and is a file)")
    if (out / ARCHIVE).is_file():
        with Archive(out / ARCHIVE) as archive:
            held = archive.count()
        if held:
            raise fail("out", str(out), f"already holds a run ({held} evaluations): choose another folder "
                                        f"with --out, or continue it with 'cedo resume {out}'")


def _report_path(result: StudyResult) -> Path:
    """``out/report.html``, which the command wrote with the plots (``moo.report.outputs``)."""
    return Path(result.out) / REPORT


def _summary(result: StudyResult, report: Path) -> None:
    out = result.out
    say(f"results in {out}/")
    say(f"  front:  {out / 'front.csv'}")
    say(f"  report: {report}")
    hv = result.history[-1]["hypervolume"] if result.history else float("nan")
    say(f"front: {len(result.front)} designs of {len(result.X)} evaluated, hypervolume {hv:.4f}, "
        f"{result.seconds:.1f} s")
    say(f"reach: {reach_rule(result)}")
    say(f"accommodation: {accommodation_line(result)}")
    lines = span_lines(result)
    say(f"for everyone: {lines[0]}")
    for line in lines[1:]:
        say(f"  {line}")
    knee = select_designs(result).get("knee")
    coded = knee is not None and isinstance(result.study, Study)
    check = rounded_check(result.study, result, knee) if coded else None
    band = noise_band(result.study, result, knee) if coded else None
    for line in knee_lines(result, check, band):
        say(line)


def _incidents(out: Path, debug: bool) -> None:
    """What went wrong on the way, after the summary: dead workers, interrupts, failed designs
    (each listed, the first one's traceback on stderr with ``--debug``)."""
    events, failures = read_incidents(out)
    from_faults = incident_lines(events, failures)
    for line in from_faults:
        say(line)
    for f in failures[:MAX_LISTED]:
        say(f"  failed: {describe_design(f['design'])}: {' '.join(f['message'].split())}")
    if len(failures) > MAX_LISTED:
        print(f"  ... and {len(failures) - MAX_LISTED} more (see the report)")
    if failures:
        if debug:
            say(f"traceback of the first failed design ({describe_design(failures[0]['design'])}):\n"
                + failures[0]["traceback"].rstrip(), file=sys.stderr)
        else:
            print("  (--debug prints the traceback of the first)")


def run_parsed(args: argparse.Namespace, study: Study, ref: str | None) -> int:
    """``cedo run`` of ``study`` (its reference ``ref``) with the parsed options of ``cedo run``."""
    pop_size, n_gen = study.quick if args.quick else (study.pop_size, study.n_gen)
    pop_size = args.pop_size if args.pop_size is not None else pop_size
    n_gen = args.n_gen if args.n_gen is not None else n_gen
    out = Path(args.out) if args.out is not None else Path("results") / study.name
    check_out(out)                  # a new folder or one of cedo's: never /, ~, a system path, a user's folder
    check_folder(out)
    existed = out.exists()
    with _locks():
        _hold(out)
        try:
            _fresh_out(out)
            with _backend(args) as backend:
                n_jobs = capped_n_jobs(args.n_jobs, backend)
                result = run_study(study, seed=args.seed, pop_size=pop_size, n_gen=n_gen, n_jobs=n_jobs,
                                   algorithm=args.algorithm, out=out, backend=backend, progress=_progress(args),
                                   log=_log(args), study_ref=ref,
                                   max_worker_restarts=args.max_worker_restarts, fail_fast=args.fail_fast)
                write_plots_and_report(result)      # the search, then the report (the search knows nothing of it)
        except BaseException:
            if not existed:
                _drop_empty_folder(out)
            raise
        _summary(result, _report_path(result))
        _incidents(out, args.debug)
    return 0


def _drop_empty_folder(out: Path) -> None:
    """A run that stopped: the folder this command made goes if it holds nothing but its lock
    (run_study already removed an archive that holds nothing)."""
    while _HELD:
        _HELD.pop().release()
    if out.is_dir() and all(p.name == LOCK for p in out.iterdir()):
        (out / LOCK).unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            out.rmdir()


def command_run(args: argparse.Namespace) -> int:
    """``cedo run [STUDY]``: the search, then the report."""
    study, ref = resolve_study(args.study if args.study is not None else DEFAULT_STUDY)
    return run_parsed(args, study, ref)


def command_resume(args: argparse.Namespace) -> int:
    """``cedo resume DIR``: finish a killed run, then the report."""
    check_folder(Path(args.dir))
    with _locks():
        _hold(Path(args.dir), create=False)
        read_study_json(Path(args.dir))         # a damaged study.json: refused now, not after the run
        with _backend(args) as backend:
            result = resume(Path(args.dir), study=args.study, n_jobs=capped_n_jobs(args.n_jobs, backend),
                            backend=backend, progress=_progress(args), log=_log(args),
                            max_worker_restarts=args.max_worker_restarts, fail_fast=args.fail_fast,
                            retry_failed=args.retry_failed)
            write_plots_and_report(result)
        _summary(result, _report_path(result))
        _incidents(Path(args.dir), args.debug)
    return 0


def command_report(args: argparse.Namespace) -> int:
    """The report from the archive alone (no lock, no import); --study re-plans the pictures."""
    out = Path(args.dir)
    check_folder(out)
    study = None
    if args.study is not None:
        study, _, _ = study_for_folder(out, args.study, purpose="redrawing the design pictures")
    try:
        path = report_from_folder(out, study)
    except OSError as exc:
        if exc.errno not in _CANNOT_WRITE:
            raise
        raise fail("results folder", str(out), f"cannot write {exc.filename or 'into it'} ({exc.strerror}): "
                   "cedo report writes report.html and plots/ into the folder; report a copy of it "
                   "made where you may write") from None
    say(path)
    return 0


# what writing into a folder on read-only media, an immutable folder or another user's says
_CANNOT_WRITE = (errno.EROFS, errno.EPERM, errno.EACCES)


# The folder locks this command holds (``_hold``); ``_locks`` releases them when it ends.
_HELD: list[FolderLock] = []


def _hold(out: Path, *, create: bool = True) -> None:
    """Lock a results folder for the rest of this command: the run or resume and its report."""
    _HELD.append(FolderLock(out, create=create).acquire())


@contextmanager
def _locks() -> Iterator[None]:
    """Release the folder locks taken inside (``_hold``), however the command ends."""
    try:
        yield
    finally:
        while _HELD:
            _HELD.pop().release()


def study_main(study: Study, argv: Sequence[str] | None = None) -> int:
    """The command line of one study script (``moo.cli.study_main``): the options of ``cedo run``
    without STUDY, running ``study``."""
    if not isinstance(study, Study):
        raise TypeError(f"study_main needs a moo.study.Study, not {type(study).__name__}")
    ref = study_reference(study)
    if ref is None:
        prog = "python STUDY_FILE"
    elif ".py:" in ref:
        prog = f"python {Path(ref.rsplit(':', 1)[0]).name}"
    else:
        prog = f"python -m {ref.rsplit(':', 1)[0]}"
    parser = Parser(prog=prog, description=study.description or f"Run the study {study.name!r}.")
    add_run_options(parser)
    args = parser.parse_args(argv)
    return run_command(lambda a: run_parsed(a, study, ref), args)
