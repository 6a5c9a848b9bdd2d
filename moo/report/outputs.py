"""The pictures and the page of a finished run: ``out/plots/`` and ``out/report.html``, written
the same way by ``run_study(out=...)`` (and so ``resume``) for Python users and by the CLI."""

from __future__ import annotations

from pathlib import Path

from .plots import make_plots
from .report import write_report
from .results import StudyResult


def write_plots_and_report(result: StudyResult) -> Path:
    """Write the plots (``out/plots/``) and ``out/report.html`` of a result with a folder.

    Returns
    -------
    Path : the report's path
    """
    return Path(write_report(result, plots=make_plots(result)))
