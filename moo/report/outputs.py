"""The pictures and the page of a finished run: ``out/plots/`` and ``out/report.html``.

The search (``moo.search.run``) writes the archive, ``front.csv`` and ``study.json`` and knows
nothing of the report; its callers write the report after it: ``cedo run`` and ``cedo resume``
(``moo.cli``), and, for Python users, :func:`run_and_report` and :func:`resume_and_report`,
which behave as ``run_study`` and ``resume`` did before the search and the report were two
rooms (``run_study(out=...)`` wrote the report by default, ``resume`` on request).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..search.lock import FolderLock
from ..search.results import StudyResult
from ..search.run import resume, run_study
from ..study import Study
from .plots import make_plots
from .report import write_report


def write_plots_and_report(result: StudyResult) -> Path:
    """Write the plots (``out/plots/``) and ``out/report.html`` of a result with a folder.

    Returns
    -------
    Path : the report's path
    """
    return Path(write_report(result, plots=make_plots(result)))


def _report(result: StudyResult, command: str) -> None:
    """The report of a result with a folder, under the folder's lock (re-entrant: a caller
    that holds it, as the command line does, keeps it)."""
    if result.out is not None:
        with FolderLock(result.out, command=command, create=False):
            write_plots_and_report(result)


def run_and_report(study: Study, *args: Any, report: bool = True, **kwargs: Any) -> StudyResult:
    """``moo.search.run.run_study`` (same parameters), then, with ``out`` and ``report``, the
    plots and ``out/report.html`` as ``cedo run`` writes them."""
    result = run_study(study, *args, **kwargs)
    if report:
        _report(result, "cedo run")
    return result


def resume_and_report(out: str | Path, *, report: bool = False, **kwargs: Any) -> StudyResult:
    """``moo.search.run.resume`` (same parameters), then, with ``report``, the plots and
    ``out/report.html`` as ``cedo resume`` writes them (off by default, as ``resume`` had it:
    they re-plan designs, running the study's code again)."""
    result = resume(out, **kwargs)
    if report:
        _report(result, "cedo resume")
    return result
