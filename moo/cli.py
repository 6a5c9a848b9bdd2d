"""The ``cedo`` command line.

``cedo run [STUDY]`` searches a study's design space (with its algorithm, NSGA-II by default) and
writes the results folder (archive, front.csv, study.json, plots, report.html); ``cedo resume DIR
[--study S]`` finishes a killed run; ``cedo report DIR [--study S]`` rebuilds the plots and the
report from the archive alone (a results folder is data: neither imports the study it names, see
``moo.search.loader``; a run and a resume hold the folder's lock, ``moo.search.lock``); ``cedo list`` lists the
built-in studies; ``cedo plan STUDY`` plans one design and draws every case, optionally with a
human operator at the local minima (``--interactive``) or the replay of one's log
(``--replay``); ``cedo view DIR [--study S]`` serves a 3-D viewer of the front on 127.0.0.1
(``moo.view``); ``cedo design STUDY`` serves a live design session of a study (a control per
design variable, the design re-planned on the workers as it moves, a button storing it into a
results folder, ``moo.view.design``); ``cedo show`` draws the models. ``study_main(STUDY)`` is the entry point of
``python -m studies.NAME``.

Bad input never shows a traceback: one line beginning ``error:`` on stderr and exit status 2.
A run that stops before its end (workers kept dying, ``--fail-fast``) says so in one such line,
naming the command that continues it; an interrupt (Ctrl-C, SIGTERM) prints ``interrupted: ...``
and exits with 130 or 143. A design that fails in the study's code does not stop a run: the
summary counts it, and ``--debug`` prints the first failure's traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import functools
import json
import re
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any, NoReturn

from ergo.evaluate import Case
from kinematics import draw
from kinematics.errors import InputError, fail
from kinematics.planning import ReplayOperator, TerminalOperator, default_policy
from kinematics.scene import Scene

from .cli_options import (
    add_backend_options,
    add_fault_options,
    add_progress_option,
    add_run_options,
    int_at_least,
    n_jobs,
)
from .folder import check_folder, check_out
from .report.decision import select_designs, span_lines
from .report.designs import knee_lines
from .report.display import rounded_check
from .report.outputs import write_plots_and_report
from .report.report import REPORT, report_from_folder
from .search.archive import ARCHIVE, Archive
from .search.faults import (
    MAX_LISTED,
    Interrupted,
    RunStopped,
    describe_design,
    incident_lines,
    raise_interrupted,
    read_incidents,
)
from .search.loader import (
    UNREGISTERED,
    builtin_references,
    load_study,
    resolve_study,
    study_for_folder,
    study_reference,
)
from .search.lock import LOCK, FolderLock
from .search.problem import capped_n_jobs
from .search.results import StudyResult, accommodation_line, reach_rule
from .search.run import resume, run_study
from .search.schema import read_study_json
from .space import VariableKind
from .study import Study, plan_design
from .text import terminal_text
from .view import Viewer
from .view.design import DesignSession

DEFAULT_STUDY = "workstation"
OPERATOR_LOG = "operator_log.json"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``error: ...``, exit 2) instead of usage dumps."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(2)


def version() -> str:
    """cedo's installed version, or "0+unknown" in a source tree that is not installed."""
    try:
        return metadata.version("cedo")
    except metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


def _say(*parts: object, file: Any = None, flush: bool = False) -> None:
    """print, with every control character shown as an escape (``moo.text.terminal_text``): what a
    results folder recorded (a study_ref, a failure's message) may hold terminal escape codes."""
    print(*(terminal_text(p) for p in parts), file=file if file is not None else sys.stdout, flush=flush)


# --------------------------------------------------------------------------- run, resume, report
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
    _say(f"results in {out}/")
    _say(f"  front:  {out / 'front.csv'}")
    _say(f"  report: {report}")
    hv = result.history[-1]["hypervolume"] if result.history else float("nan")
    _say(f"front: {len(result.front)} designs of {len(result.X)} evaluated, hypervolume {hv:.4f}, "
         f"{result.seconds:.1f} s")
    _say(f"reach: {reach_rule(result)}")
    _say(f"accommodation: {accommodation_line(result)}")
    lines = span_lines(result)
    _say(f"for everyone: {lines[0]}")
    for line in lines[1:]:
        _say(f"  {line}")
    knee = select_designs(result).get("knee")
    check = rounded_check(result.study, result, knee) if knee is not None and isinstance(result.study, Study) else None
    for line in knee_lines(result, check):
        _say(line)


def _incidents(out: Path, debug: bool) -> None:
    """What went wrong on the way, after the summary: dead workers, interrupts, failed designs
    (each listed, the first one's traceback on stderr with ``--debug``)."""
    events, failures = read_incidents(out)
    from_faults = incident_lines(events, failures)
    for line in from_faults:
        _say(line)
    for f in failures[:MAX_LISTED]:
        _say(f"  failed: {describe_design(f['design'])}: {' '.join(f['message'].split())}")
    if len(failures) > MAX_LISTED:
        print(f"  ... and {len(failures) - MAX_LISTED} more (see the report)")
    if failures:
        if debug:
            _say(f"traceback of the first failed design ({describe_design(failures[0]['design'])}):\n"
                 + failures[0]["traceback"].rstrip(), file=sys.stderr)
        else:
            print("  (--debug prints the traceback of the first)")


def _run_study(args: argparse.Namespace, study: Study, ref: str | None) -> int:
    pop_size, n_gen = study.quick if args.quick else (study.pop_size, study.n_gen)
    pop_size = args.pop_size if args.pop_size is not None else pop_size
    n_gen = args.n_gen if args.n_gen is not None else n_gen
    out = Path(args.out) if args.out is not None else Path("results") / study.name
    check_out(out)                  # a new folder or one of cedo's: never /, ~, a system path, a user's folder
    check_folder(out)
    existed = out.exists()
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


def _run(args: argparse.Namespace) -> int:
    study, ref = resolve_study(args.study if args.study is not None else DEFAULT_STUDY)
    return _run_study(args, study, ref)


def _resume(args: argparse.Namespace) -> int:
    check_folder(Path(args.dir))
    _hold(Path(args.dir), create=False)
    read_study_json(Path(args.dir))         # a damaged study.json: refused now, not after the run
    with _backend(args) as backend:
        result = resume(Path(args.dir), study=args.study, n_jobs=capped_n_jobs(args.n_jobs, backend), backend=backend,
                        progress=_progress(args), log=_log(args), max_worker_restarts=args.max_worker_restarts,
                        fail_fast=args.fail_fast, retry_failed=args.retry_failed)
        write_plots_and_report(result)
    _summary(result, _report_path(result))
    _incidents(Path(args.dir), args.debug)
    return 0


def _report(args: argparse.Namespace) -> int:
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
    _say(path)
    return 0


# what writing into a folder on read-only media, an immutable folder or another user's says
_CANNOT_WRITE = (errno.EROFS, errno.EPERM, errno.EACCES)


# The folder locks this command holds (``_hold``); ``_call`` releases them when it ends.
_HELD: list[FolderLock] = []


def _hold(out: Path, *, create: bool = True) -> None:
    """Lock a results folder for the rest of this command: the run or resume and its report."""
    _HELD.append(FolderLock(out, create=create).acquire())


def _list(args: argparse.Namespace) -> int:
    """The built-in studies of the registry (``moo.search.loader.GROUP``), one a line."""
    references = builtin_references()
    if not references:
        raise InputError(UNREGISTERED)
    width = max(len(n) for n in references)
    for name, ref in references.items():
        study = load_study(ref)
        description = study.description or (sys.modules[ref.split(":")[0]].__doc__ or "").strip()
        print(f"{name:{width}s}  {description.splitlines()[0] if description else ''}".rstrip())
    return 0


# --------------------------------------------------------------------------- plan
def _design_values(study: Study, assignments: Sequence[str]) -> dict:
    """The centre of the space with ``NAME=VALUE`` overrides, as the designer's values."""
    space = study.space
    values = space.decode(space.centre())
    variables = {v.name: v for v in space.variables}
    for text in assignments:
        name, sep, raw = text.partition("=")
        name, raw = name.strip(), raw.strip()
        if not sep or not name or not raw:
            raise fail("design", text, "expected NAME=VALUE, e.g. " + f"{space.names[0]}=0.1")
        if name not in variables:
            raise fail("design variable", name, "allowed: " + ", ".join(space.names))
        var = variables[name]
        if var.kind is VariableKind.CHOICE:
            by_text = {str(c): c for c in var.choices}
            values[name] = by_text.get(raw, raw)
        else:
            try:
                values[name] = float(raw)
            except ValueError:
                values[name] = raw          # encode names the variable and says what is allowed
    return values


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.-]+", "_", text).strip("_")


def _draw_case(case: Case, scene: Scene, path: Path) -> Path:
    """A picture of one planned case: the robot's plan in its plane, or the person in 3-D
    (the scene, the final posture and the hand's trace)."""
    result = case.result
    title = (f"{case.label} / {case.task}\n{result.status.value}, {result.n_steps} steps, "
             f"D = {result.distance:.3f} m, {len(result.interventions)} interventions")
    return draw.plan_picture(case.model, result, path, scene=scene, target=case.target, gaze=case.gaze_target,
                             effector=case.effector, title=title)


def _session_operator(kind: str, out: Path, log: Path | None) -> TerminalOperator | ReplayOperator:
    """One operator for the whole planning session: its decisions over every case go to one
    log in order, and a replay reads them back in the same order."""
    if kind == "interactive":
        class SessionOperator(TerminalOperator):
            def begin(self) -> None:        # keep the decisions of the earlier cases in the log
                pass

        path = out / OPERATOR_LOG
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"format": "cedo-operator-log/1", "decisions": []}, indent=1))
        # The dialogue goes to stderr so that stdout holds only the results.
        return SessionOperator(stdin=sys.stdin, stdout=sys.stderr, log=path,
                               picture=functools.partial(draw.plan_state_picture, folder=out / "operator"))

    class SessionReplay(ReplayOperator):
        def begin(self) -> None:            # one position over the cases, not one per case
            pass

    return SessionReplay(log)


def _plan(args: argparse.Namespace) -> int:
    study, _ = resolve_study(args.study)
    values = _design_values(study, args.design or ())
    x = study.space.encode(values)
    design = study.space.decode(x)
    labels = [m.label for m in study.members]
    tasks = [t.name for t in study.tasks]
    for name in args.mannequin or ():
        if name not in labels:
            raise fail("mannequin", name, "allowed: " + ", ".join(repr(n) for n in labels))
    for name in args.task or ():
        if name not in tasks:
            raise fail("task", name, "allowed: " + ", ".join(repr(n) for n in tasks))
    out = Path(args.out) if args.out is not None else Path("results") / study.name / "plan"
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "expected a folder (it exists and is a file)")
    operator = None
    if args.interactive or args.replay is not None:
        operator = _session_operator("interactive" if args.interactive else "replay", out,
                                     None if args.replay is None else Path(args.replay))
        if study.planner.max_seconds is not None:
            # A wall-time budget would make the plan depend on how long the operator thinks.
            study = dataclasses.replace(study, planner=dataclasses.replace(study.planner, max_seconds=None))
            print("note: the planner's wall-time budget is off while an operator decides", file=sys.stderr)
    print("design: " + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in design.items())
          + f"  (seed {args.seed})")
    chosen = [(m, t) for m in labels if not args.mannequin or m in args.mannequin
              for t in tasks if not args.task or t in args.task]
    pictures = []
    for label, task in chosen:
        policy = None
        if operator is not None:
            folder = out / "operator" / _slug(f"{label}_{task}")
            operator.picture = (None if args.replay is not None
                                else functools.partial(draw.plan_state_picture, folder=folder))
            policy = default_policy(operator=operator)
        scene, cases = plan_design(study, x, args.seed, members=[label], tasks=[task], policy=policy)
        for case in cases:
            r = case.result
            helped = sum(e.helped for e in r.interventions)
            print(f"{case.label} / {case.task}: status={r.status.value} steps={r.n_steps} "
                  f"distance={r.distance:.4f} m interventions={len(r.interventions)} ({helped} helped)")
            pictures.append(_draw_case(case, scene, out / f"{_slug(case.label + '_' + case.task)}.png"))
    if args.replay is not None and operator.position < len(operator.entries):
        raise fail("replay log", args.replay, f"{len(operator.entries) - operator.position} of its decisions were "
                                              "never asked for: the replay diverged")
    for path in pictures:
        print(f"picture: {path}")
    if args.interactive:
        print(f"operator log: {out / OPERATOR_LOG}")
    return 0


# --------------------------------------------------------------------------- show
def _show(args: argparse.Namespace) -> int:
    for path in draw.show(args.out, args.mannequin):
        print(path)
    return 0


# --------------------------------------------------------------------------- view
def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a TCP port 1..65535 (0: any free one), got {text!r}")
    return value


def _serve(tool: Any, port: int | None, banner: list[str], ended: str) -> int:
    """Start a browser tool (the viewer, a design session) on 127.0.0.1 and serve until Ctrl-C."""
    try:
        try:
            tool.start(port)
        except OSError as exc:       # the port is taken, or not ours to bind
            raise fail("port", port, f"cannot serve on 127.0.0.1 ({exc.strerror or exc})") from None
        for line in banner:
            _say(line.replace("{url}", tool.url), flush=True)
        threading.Event().wait()
    except KeyboardInterrupt:        # Ctrl-C or SIGTERM: the normal end of a browser tool
        print(ended, file=sys.stderr)
    finally:
        tool.stop()
    return 0


def _view(args: argparse.Namespace) -> int:
    """Serve the 3-D viewer of a results folder until Ctrl-C (re-planning needs the study's code)."""
    check_folder(Path(args.dir))
    study, _, _ = study_for_folder(Path(args.dir), args.study, purpose="view (re-planning the designs)")
    viewer = Viewer(args.dir, study)
    return _serve(viewer, args.port, [f"viewer of {args.dir}: " "{url} (Ctrl-C stops it)"], "viewer stopped")


def _design(args: argparse.Namespace) -> int:
    """Serve a live design session of a study until Ctrl-C; it stores into --out."""
    study, ref = resolve_study(args.study)
    out = Path(args.out) if args.out is not None else Path("results") / study.name
    check_out(out)
    check_folder(out)
    session = DesignSession(study, out, seed=args.seed, workers=args.workers, study_ref=ref)
    banner = [f"design session of {study.name}: " "{url} (Ctrl-C stops it)",
              f"  starts from {session.origin}, seed {session.seed}; 'Store in archive' stores into {out}/"]
    return _serve(session, args.port, banner, "design session stopped")


# --------------------------------------------------------------------------- the parser
def build_parser() -> argparse.ArgumentParser:
    """The ``cedo`` parser: run, resume, report, list, plan, view, design, show."""
    parser = _Parser(prog="cedo", description="cedo: constrained-environment design optimiser.")
    parser.add_argument("--version", action="version", version=f"cedo {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser("run", help="optimise a study's design with its algorithm; writes the results folder",
                         description="Search a study's design space with its algorithm; write the archive, front.csv, "
                                     "study.json, the plots and report.html into the results folder.")
    run.add_argument("study", nargs="?", default=None, metavar="STUDY",
                     help=f"a built-in study (see 'cedo list') or a Python file defining STUDY "
                          f"(default {DEFAULT_STUDY})")
    add_run_options(run)
    run.set_defaults(func=_run)

    res = sub.add_parser("resume", help="finish a killed run, re-using every archived evaluation",
                         description="Continue a run to the same final front; archived designs are read back.")
    res.add_argument("dir", metavar="DIR", help="the run's results folder")
    res.add_argument("--study", default=None, metavar="FILE_OR_NAME",
                     help="the study's code, as 'cedo run' takes it; needed unless the run was of a built-in study "
                          "(a results folder is data: the study it names is never imported)")
    res.add_argument("--n-jobs", type=n_jobs, default=None, metavar="J",
                     help="parallel workers (default: the run's, else 2)")
    add_backend_options(res)
    add_progress_option(res)
    add_fault_options(res, resume=True)
    res.set_defaults(func=_resume)

    rep = sub.add_parser("report", help="rebuild the plots and report.html of a results folder",
                         description="Rebuild the plots and report.html from a results folder's archive alone "
                                     "(nothing is imported; the design pictures the run drew are kept).")
    rep.add_argument("dir", metavar="DIR", help="the run's results folder")
    rep.add_argument("--study", default=None, metavar="FILE_OR_NAME",
                     help="also re-plan and draw the selected designs with this study (as 'cedo run' takes it)")
    rep.set_defaults(func=_report)

    lst = sub.add_parser("list", help="list the built-in studies",
                         description="List the built-in studies (cedo run NAME) with their descriptions.")
    lst.set_defaults(func=_list)

    pl = sub.add_parser("plan", help="plan one design and draw each (mannequin, task), optionally with an operator",
                        description="Plan one design (default: the centre of the space) for the study's "
                                    "mannequins and tasks; print each case and draw it.")
    pl.add_argument("study", metavar="STUDY", help="a built-in study or a Python file defining STUDY")
    pl.add_argument("--design", nargs="+", action="extend", metavar="NAME=VALUE",
                    help="design variables to set (the others stay at the centre of the space)")
    pl.add_argument("--mannequin", nargs="+", action="extend", metavar="LABEL",
                    help="the mannequins or robots to plan, by label (default all)")
    pl.add_argument("--task", nargs="+", action="extend", metavar="NAME", help="the tasks to plan (default all)")
    pl.add_argument("--seed", type=int_at_least(0), default=1, metavar="S", help="the study seed (default 1)")
    pl.add_argument("--out", default=None, metavar="DIR", help="folder for the pictures (default results/STUDY/plan)")
    who = pl.add_mutually_exclusive_group()
    who.add_argument("--interactive", action="store_true",
                     help=f"ask on the terminal at each local minimum first; the decisions go to DIR/{OPERATOR_LOG}")
    who.add_argument("--replay", default=None, metavar="LOG", help="replay an operator log: the same trajectories")
    pl.set_defaults(func=_plan)

    view = sub.add_parser("view", help="serve a 3-D viewer of a results folder's front on 127.0.0.1",
                          description="Serve a local 3-D viewer (viser) of a results folder: the front's designs "
                                      "with their objectives; the chosen design re-planned from the archive's seed, "
                                      "its scene and its people playing their trajectories, and its breakdown; a "
                                      "case re-planned with you as the operator at its local minima.")
    view.add_argument("dir", metavar="RESULTS", help="the run's results folder")
    view.add_argument("--port", type=_port, default=None, metavar="N", help="the port (default: a free one)")
    view.add_argument("--study", default=None, metavar="FILE_OR_NAME",
                      help="the study's code, as 'cedo run' takes it; needed unless the run was of a built-in study "
                           "(a results folder is data: the study it names is never imported)")
    view.set_defaults(func=_view)

    des = sub.add_parser("design", help="serve a live design session of a study on 127.0.0.1",
                         description="Serve a local live design session (viser): a slider or a dropdown per design "
                                     "variable; moving one re-plans the population on the workers and shows the "
                                     "scene, the people's trajectories, the objectives and the breakdown; 'Store in "
                                     "archive' stores the design into the results folder like any evaluated design.")
    des.add_argument("study", metavar="STUDY", help="a built-in study or a Python file defining STUDY")
    des.add_argument("--out", default=None, metavar="RESULTS",
                     help="the results folder to store into (default results/STUDY_NAME); if it holds evaluations "
                          "of the study, the session starts from the knee of its front, with its seed")
    des.add_argument("--port", type=_port, default=None, metavar="N", help="the port (default: a free one)")
    des.add_argument("--workers", type=int_at_least(1), default=None, metavar="N",
                     help="worker processes planning the population (default 2)")
    des.add_argument("--seed", type=int_at_least(0), default=None, metavar="S",
                     help="the study seed (default: the results folder's, else 1)")
    des.add_argument("--debug", action="store_true", help="print the traceback of an error loading the study's code")
    des.set_defaults(func=_design)

    show = sub.add_parser("show", help="draw the mannequins (standing, seated) and the RRR robots to PNG")
    draw.add_arguments(show)
    show.set_defaults(func=_show)
    return parser


@contextmanager
def _signals() -> Iterator[None]:
    """SIGTERM stops a command as Ctrl-C does (``moo.search.faults.Interrupted``), while it runs; the
    handlers are put back after (signal handlers belong to the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, raise_interrupted), signal.getsignal(signal.SIGINT)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous[0])
        signal.signal(signal.SIGINT, previous[1])


def _print_traceback(exc: InputError) -> None:
    """With --debug, where an error came from, on stderr: the traceback of the study code's own
    exception when loading converted it (``moo.search.loader``), else the InputError's, through the
    user's scene code if it was raised there."""
    trace = getattr(exc, "traceback", None) or "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    print(trace.rstrip(), file=sys.stderr)


def _call(func: Callable[[argparse.Namespace], int | None], args: argparse.Namespace) -> int:
    with _signals():
        try:
            return int(func(args) or 0)
        except InputError as exc:   # a FolderInUse too: it names the process that holds the folder
            if getattr(args, "debug", False):
                _print_traceback(exc)
            _say(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        except RunStopped as exc:
            if exc.traceback and getattr(args, "debug", False):
                _say(exc.traceback.rstrip(), file=sys.stderr)
            _say(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        except OSError as exc:      # the user's paths: a file in the way, a read-only mount, /proc, no space
            if getattr(args, "debug", False):
                traceback.print_exc()
            where = exc.filename if exc.filename is not None else ""
            what = exc.strerror or type(exc).__name__
            _say(f"error: {where!s}: {what}" if where else f"error: {what}: {' '.join(str(exc).split())}",
                 file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:    # from a run it names the folder; a bare Ctrl-C elsewhere does not
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)     # a second Ctrl-C must not cut the message short
            stop = exc if isinstance(exc, Interrupted) else Interrupted()
            print(str(stop), file=sys.stderr)
            return stop.exit_status
        finally:
            while _HELD:
                _HELD.pop().release()


def main(argv: Sequence[str] | None = None) -> int:
    """The ``cedo`` command; its exit status (2 on bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    return _call(args.func, args)


def study_main(study: Study, argv: Sequence[str] | None = None) -> int:
    """The command line of one study script (``python -m studies.NAME``): the options of
    ``cedo run`` without STUDY, running ``study``."""
    if not isinstance(study, Study):
        raise TypeError(f"study_main needs a moo.study.Study, not {type(study).__name__}")
    ref = study_reference(study)
    if ref is None:
        prog = "python STUDY_FILE"
    elif ".py:" in ref:
        prog = f"python {Path(ref.rsplit(':', 1)[0]).name}"
    else:
        prog = f"python -m {ref.rsplit(':', 1)[0]}"
    parser = _Parser(prog=prog, description=study.description or f"Run the study {study.name!r}.")
    add_run_options(parser)
    args = parser.parse_args(argv)
    return _call(lambda a: _run_study(a, study, ref), args)


if __name__ == "__main__":
    raise SystemExit(main())
