"""What can go wrong in a run that is not bad input, and what the run does about it.

* A design fails: the study's own code raises for one design (e.g. its scene builder for one
  corner of the design space). The worker returns a :class:`DesignFailure` instead of a result;
  the run archives it (``failures`` table, with its message and traceback) and NSGA-II sees the
  design as infeasible, with the worst objectives of their natural ranges (:func:`penalty`).
* A worker dies (out of memory, SIGKILL, a crash in a native library): the designs it and the
  others held are evaluated again on a fresh pool, up to a limit (:class:`WorkerDeaths` past it);
  each death is an ``events`` row.
* An interrupt (Ctrl-C, SIGTERM): :class:`Interrupted`, after everything completed is committed.

A run that stops for one of these raises :class:`RunStopped` (the command line: one line, exit 2)
or :class:`Interrupted` (exit 128 + the signal), each naming the command that continues it.
:func:`incident_lines` tells the user what happened (``moo.report.incidents`` puts it in the report).
"""

from __future__ import annotations

import json
import re
import signal
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ergo import objectives as registry

from ..folder import write_file
from ..study import Study
from .archive import ARCHIVE, read_snapshot
from .indicators import accessibility_range
from .schema import check_incidents
from .stops import Interrupted, RunStopped, raise_interrupted

# RunStopped, Interrupted and raise_interrupted live in .stops (the command line catches them
# without loading the search) and are offered here as before, by moo.faults too
__all__ = ["ARCHIVE", "FAILED_VIOLATION", "MAX_LISTED", "DesignFailure", "design_failure", "penalty", "describe_design",
           "WorkerDeaths", "DesignFailed", "RunStopped", "Interrupted", "raise_interrupted", "stopped", "interrupted",
           "worker_death_detail", "incident_lines", "read_incidents", "add_to_study_json"]

FAILED_VIOLATION = 1.0e6   # a failed design's constraint values: worse than any real violation
MAX_LISTED = 20            # failed designs listed in the command line's summary


@dataclass(frozen=True)
class DesignFailure:
    """A design whose evaluation raised in the study's code.

    x : (n_var,) canonical design vector; design : its decoded values by name
    message : "ExceptionType: text"; traceback : the formatted traceback (its causes included)
    seconds : wall time until it raised
    """

    x: np.ndarray
    design: dict
    message: str
    traceback: str
    seconds: float


def design_failure(study: Study, x: np.ndarray, exc: BaseException, seconds: float) -> DesignFailure:
    """The failure of design ``x`` (canonical) that raised ``exc``."""
    try:
        design = study.space.decode(x)
    except Exception:              # the design cannot even be decoded: keep the raw vector
        design = {name: float(v) for name, v in zip(study.space.names, x, strict=False)}
    return DesignFailure(x=np.asarray(x, dtype=float), design=design, message=f"{type(exc).__name__}: {exc}",
                         traceback="".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
                         seconds=float(seconds))


def penalty(study: Study) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) NSGA-II sees for a failed design: each objective at the worst end of its natural
    range (minimised form), every constraint (``Study.constraint_names``) violated by
    ``FAILED_VIOLATION``."""
    worst = []
    for name in study.objectives:
        spec = registry.spec(name)
        low, high = spec.natural_range(accessibility_range(study))
        worst.append(low if spec.maximised else high)
    F = registry.minimised(study.objectives, worst)[0]
    return F, np.full(len(study.constraint_names), FAILED_VIOLATION)


def describe_design(design: dict) -> str:
    """"a=0.1, b=chair" for messages."""
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in design.items())


# --------------------------------------------------------------------------- stopping a run
class WorkerDeaths(Exception):
    """Workers died more often than the run allows (raised by ``moo.search.problem.Evaluator``)."""

    def __init__(self, n_deaths: int, limit: int, detail: str, set_aside: int = 0) -> None:
        aside = (f"; {set_aside} design(s) that killed a worker of their own archived as failed (a resume moves "
                 "past them; --retry-failed tries them again)" if set_aside else "")
        super().__init__(f"a worker died {n_deaths} times ({detail}), more than max_worker_restarts={limit} allows"
                         + aside)
        self.n_deaths, self.limit, self.detail, self.set_aside = n_deaths, limit, detail, set_aside


class DesignFailed(Exception):
    """A design failed in a run that stops at the first failure (``fail_fast``)."""

    def __init__(self, failure: DesignFailure) -> None:
        super().__init__(f"design {describe_design(failure.design)} failed: {failure.message}")
        self.failure = failure


def stopped(exc: Exception, out: Path | None, n_evaluations: int) -> RunStopped:
    """The :class:`RunStopped` of a run that hit ``exc`` (WorkerDeaths or DesignFailed)."""
    if isinstance(exc, DesignFailed):
        text = f"{exc} (stopped at the first failure: fail_fast)"
        resume = "fix the study, then run 'cedo resume {out} --retry-failed' to continue"
        trace = exc.failure.traceback
    else:
        text, resume, trace = str(exc), "run 'cedo resume {out}' to continue", None
    if out is not None:
        text += f"; {n_evaluations} evaluations are in {out}; " + resume.format(out=out)
    return RunStopped(text, trace)


def interrupted(exc: KeyboardInterrupt, out: Path | None, n_evaluations: int) -> Interrupted:
    """The :class:`Interrupted` the user sees, naming the folder and the command that continues."""
    signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
    text = "interrupted"
    if out is not None:
        text += f": {n_evaluations} evaluations are in {out}; run 'cedo resume {out}' to continue"
    return Interrupted(signum, text)


def worker_death_detail(exc: BaseException) -> str:
    """What loky says about a dead worker, e.g. "SIGKILL" or "exit code 3"."""
    found = re.search(r"exit codes? of the workers? (?:are|is) \{([^}]*)\}", str(exc))
    if not found:
        return "unknown cause"
    codes = [c.strip() for c in found.group(1).split(",") if c.strip()]
    names = [re.sub(r"\(-?\d+\)$", "", c) if c.startswith("SIG") else f"exit code {c}" for c in codes]
    return ", ".join(sorted(set(names)))


# --------------------------------------------------------------------------- telling the user
def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def incident_lines(events: list[dict], failures: list[dict]) -> list[str]:
    """One line per kind of incident, e.g. "1 worker died (SIGKILL); 2 designs re-evaluated"."""
    lines = []
    deaths = [e for e in events if e["kind"] == "worker_died"]
    if deaths:
        causes = ", ".join(sorted({e["detail"] for e in deaths}))
        head = "1 worker died" if len(deaths) == 1 else f"{len(deaths)} workers died"
        lines.append(f"{head} ({causes}); {_plural(sum(e['n_designs'] for e in deaths), 'design')} re-evaluated")
    stops = [e for e in events if e["kind"] == "interrupted"]
    if stops:
        causes = ", ".join(sorted({e["detail"] for e in stops}))
        lines.append(f"interrupted {_plural(len(stops), 'time')} ({causes}) and resumed")
    if failures:
        lines.append(f"{_plural(len(failures), 'design')} failed in the study's code and counted as infeasible")
    return lines


def read_incidents(out: Path) -> tuple[list[dict], list[dict]]:
    """(events, failures) of a results folder's archive; empty when it has none."""
    if not (Path(out) / ARCHIVE).is_file():
        return [], []
    snapshot = read_snapshot(Path(out) / ARCHIVE)
    check_incidents(snapshot.failures, snapshot.events, out)
    return snapshot.events, snapshot.failures


def add_to_study_json(out: Path) -> None:
    """Add the run's incidents to ``out/study.json``: "incidents" (the summary lines), "events",
    and "failures" (each failed design's variables, generation and message)."""
    path = Path(out) / "study.json"
    events, failures = read_incidents(out)
    doc = json.loads(path.read_text())          # the run's own, just written (moo.search.results.save)
    doc["incidents"] = incident_lines(events, failures)
    doc["events"] = events
    doc["failures"] = [{"design": f["design"], "generation": f["generation"], "message": f["message"]}
                       for f in failures]
    write_file(out, "study.json", json.dumps(doc, indent=1))
