"""The ``cedo`` command line.

``cedo run [STUDY]`` searches a study's design space (with its algorithm, NSGA-II by default) and
writes the results folder (archive, front.csv, study.json, plots, report.html); ``cedo resume DIR
[--study S]`` finishes a killed run; ``cedo report DIR [--study S]`` rebuilds the plots and the
report from the archive alone (a results folder is data: neither imports the study it names, see
``moo.search.loader``; a run and a resume hold the folder's lock, ``moo.search.lock``); ``cedo
list`` lists the built-in studies; ``cedo plan STUDY`` plans one design and draws every case,
optionally with a human operator at the local minima (``--interactive``) or the replay of one's log
(``--replay``); ``cedo view DIR [--study S]`` serves a 3-D viewer of the front on 127.0.0.1
(``moo.view``); ``cedo design STUDY`` serves a live design session of a study (a control per design
variable, the design re-planned on the workers as it moves, a button storing it into a results
folder, ``moo.view.design``); ``cedo show`` draws the models. ``study_main(STUDY)`` is the entry
point of ``python -m studies.NAME``.

The commands live in ``moo.cli_run`` (run, resume, report), ``moo.cli_plan`` (plan, show) and
``moo.cli_serve`` (view, design), each imported only when its command runs: building the parser
loads neither numba, trimesh, pymoo nor the studies, so ``cedo --help`` answers at once, and
``cedo list`` reads the studies' descriptions from their source (``moo.search.registry``).

Bad input never shows a traceback: one line beginning ``error:`` on stderr and exit status 2.
A run that stops before its end (workers kept dying, ``--fail-fast``) says so in one such line,
naming the command that continues it; an interrupt (Ctrl-C, SIGTERM) prints ``interrupted: ...``
and exits with 130 or 143. A design that fails in the study's code does not stop a run: the
summary counts it, and ``--debug`` prints the first failure's traceback.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import metadata
from typing import TYPE_CHECKING, Any, NoReturn

from kinematics import draw_options
from kinematics.errors import InputError

from . import search
from .cli_options import (
    add_backend_options,
    add_fault_options,
    add_progress_option,
    add_run_options,
    int_at_least,
    n_jobs,
    tcp_port,
)
from .search.registry import UNREGISTERED, builtin_references, source_description
from .search.stops import Interrupted, RunStopped, raise_interrupted
from .text import terminal_text

if TYPE_CHECKING:
    from .study import Study

DEFAULT_STUDY = "workstation"
OPERATOR_LOG = "operator_log.json"


class Parser(argparse.ArgumentParser):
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


def say(*parts: object, file: Any = None, flush: bool = False) -> None:
    """print, with every control character shown as an escape (``moo.text.terminal_text``): what a
    results folder recorded (a study_ref, a failure's message) may hold terminal escape codes."""
    print(*(terminal_text(p) for p in parts), file=file if file is not None else sys.stdout, flush=flush)


class _Command:
    """A command's function, named ``"module:function"`` and imported when the command runs (not
    when the parser is built), so that ``cedo --help`` loads none of the heavy libraries."""

    def __init__(self, target: str) -> None:
        self.module, _, self.name = target.partition(":")

    def load(self) -> Callable[..., Any]:
        return getattr(importlib.import_module(self.module), self.name)

    def __call__(self, *args: Any) -> Any:
        return self.load()(*args)


def command_list(args: argparse.Namespace) -> int:
    """``cedo list``: the built-in studies of the registry (``moo.search.registry.GROUP``), one a
    line. Their descriptions are read from the studies' source (no study is imported, so it
    answers at once); a study whose source does not say is loaded (``moo.search`` loads its
    loader then)."""
    references = builtin_references()
    if not references:
        raise InputError(UNREGISTERED)
    width = max(len(n) for n in references)
    for name, ref in references.items():
        description = source_description(ref)
        if description is None:
            study = search.load_study(ref)
            description = study.description or (sys.modules[ref.split(":")[0]].__doc__ or "").strip()
        print(f"{name:{width}s}  {description.splitlines()[0] if description else ''}".rstrip())
    return 0


# --------------------------------------------------------------------------- the parser
def build_parser() -> argparse.ArgumentParser:
    """The ``cedo`` parser: run, resume, report, list, plan, view, design, show."""
    parser = Parser(prog="cedo", description="cedo: constrained-environment design optimiser.")
    parser.add_argument("--version", action="version", version=f"cedo {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    run = sub.add_parser("run", help="optimise a study's design with its algorithm; writes the results folder",
                         description="Search a study's design space with its algorithm; write the archive, front.csv, "
                                     "study.json, the plots and report.html into the results folder.")
    run.add_argument("study", nargs="?", default=None, metavar="STUDY",
                     help=f"a built-in study (see 'cedo list') or a Python file defining STUDY "
                          f"(default {DEFAULT_STUDY})")
    add_run_options(run)
    run.set_defaults(func=_Command("moo.cli_run:command_run"))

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
    res.set_defaults(func=_Command("moo.cli_run:command_resume"))

    rep = sub.add_parser("report", help="rebuild the plots and report.html of a results folder",
                         description="Rebuild the plots and report.html from a results folder's archive alone "
                                     "(nothing is imported; the design pictures the run drew are kept).")
    rep.add_argument("dir", metavar="DIR", help="the run's results folder")
    rep.add_argument("--study", default=None, metavar="FILE_OR_NAME",
                     help="also re-plan and draw the selected designs with this study (as 'cedo run' takes it)")
    rep.set_defaults(func=_Command("moo.cli_run:command_report"))

    lst = sub.add_parser("list", help="list the built-in studies",
                         description="List the built-in studies (cedo run NAME) with their descriptions.")
    lst.set_defaults(func=command_list)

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
    pl.set_defaults(func=_Command("moo.cli_plan:command_plan"))

    view = sub.add_parser("view", help="serve a 3-D viewer of a results folder's front on 127.0.0.1",
                          description="Serve a local 3-D viewer (viser) of a results folder: the front's designs "
                                      "with their objectives; the chosen design re-planned from the archive's seed, "
                                      "its scene and its people playing their trajectories, and its breakdown; a "
                                      "case re-planned with you as the operator at its local minima.")
    view.add_argument("dir", metavar="RESULTS", help="the run's results folder")
    view.add_argument("--port", type=tcp_port, default=None, metavar="N", help="the port (default: a free one)")
    view.add_argument("--study", default=None, metavar="FILE_OR_NAME",
                      help="the study's code, as 'cedo run' takes it; needed unless the run was of a built-in study "
                           "(a results folder is data: the study it names is never imported)")
    view.set_defaults(func=_Command("moo.cli_serve:command_view"))

    des = sub.add_parser("design", help="serve a live design session of a study on 127.0.0.1",
                         description="Serve a local live design session (viser): a slider or a dropdown per design "
                                     "variable; moving one re-plans the population on the workers and shows the "
                                     "scene, the people's trajectories, the objectives and the breakdown; 'Store in "
                                     "archive' stores the design into the results folder like any evaluated design.")
    des.add_argument("study", metavar="STUDY", help="a built-in study or a Python file defining STUDY")
    des.add_argument("--out", default=None, metavar="RESULTS",
                     help="the results folder to store into (default results/STUDY_NAME); if it holds evaluations "
                          "of the study, the session starts from the knee of its front, with its seed")
    des.add_argument("--port", type=tcp_port, default=None, metavar="N", help="the port (default: a free one)")
    des.add_argument("--workers", type=int_at_least(1), default=None, metavar="N",
                     help="worker processes planning the population (default 2)")
    des.add_argument("--seed", type=int_at_least(0), default=None, metavar="S",
                     help="the study seed (default: the results folder's, else 1)")
    des.add_argument("--debug", action="store_true", help="print the traceback of an error loading the study's code")
    des.set_defaults(func=_Command("moo.cli_serve:command_design"))

    show = sub.add_parser("show", help="draw the mannequins (standing, seated) and the RRR robots to PNG")
    draw_options.add_arguments(show)
    show.set_defaults(func=_Command("moo.cli_plan:command_show"))
    return parser


@contextmanager
def _signals() -> Iterator[None]:
    """SIGTERM stops a command as Ctrl-C does (``moo.search.stops.Interrupted``), while it runs; the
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


def run_command(func: Callable[[argparse.Namespace], int | None], args: argparse.Namespace) -> int:
    """Run a command's function on its parsed arguments; its exit status. Bad input and a run
    that stopped: one line beginning ``error:`` on stderr, 2; an interrupt: 128 + the signal."""
    with _signals():
        try:
            return int(func(args) or 0)
        except InputError as exc:   # a FolderInUse too: it names the process that holds the folder
            if getattr(args, "debug", False):
                _print_traceback(exc)
            say(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        except RunStopped as exc:
            if exc.traceback and getattr(args, "debug", False):
                say(exc.traceback.rstrip(), file=sys.stderr)
            say(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        except OSError as exc:      # the user's paths: a file in the way, a read-only mount, /proc, no space
            if getattr(args, "debug", False):
                traceback.print_exc()
            where = exc.filename if exc.filename is not None else ""
            what = exc.strerror or type(exc).__name__
            say(f"error: {where!s}: {what}" if where else f"error: {what}: {' '.join(str(exc).split())}",
                file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:    # from a run it names the folder; a bare Ctrl-C elsewhere does not
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)     # a second Ctrl-C must not cut the message short
            stop = exc if isinstance(exc, Interrupted) else Interrupted()
            print(str(stop), file=sys.stderr)
            return stop.exit_status


def main(argv: Sequence[str] | None = None) -> int:
    """The ``cedo`` command; its exit status (2 on bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    return run_command(args.func, args)


def study_main(study: Study, argv: Sequence[str] | None = None) -> int:
    """The command line of one study script (``python -m studies.NAME``): the options of
    ``cedo run`` without STUDY, running ``study``."""
    return _Command("moo.cli_run:study_main")(study, argv)


if __name__ == "__main__":
    raise SystemExit(main())
