"""How results are named, written and coloured: the objective and variable labels, the number
format and the colours that every plot (:mod:`moo.report.plots`, :mod:`moo.report.drivers`) and the report share.

Every objective label says its sense ("rula (min)"); senses, units and wording come from
``ergo.objectives``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ergo.objectives import spec

from ..folder import open_for_write
from ..search.indicators import accessibility_range, attempts, n_cases
from ..space import Variable
from ..study import Study
from ..summary import StudySummary

if TYPE_CHECKING:
    from matplotlib.figure import Figure

COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22")
FRONT_COLOUR = "#d62728"
ALL_COLOUR = "#9a9a9a"
SELECTED_MARKERS = {"knee": "*", "best": "D"}
DPI = 110


# --------------------------------------------------------------------------- labels
def sense(objective: str) -> str:
    """"max" or "min": the natural sense of an objective."""
    return spec(objective).sense.value


def objective_unit(study: Study | StudySummary, objective: str) -> str:
    """What an objective's numbers are, for axis labels ("cases reached, of 6")."""
    if objective == "accessibility" and attempts(study) > 1:
        return f"distinct solutions, {attempts(study)} attempts per case, of {accessibility_range(study)}"
    return spec(objective).describe_unit(n_cases(study), study.evaluation.aggregate)


def objective_label(study: Study | StudySummary, objective: str, *, unit: bool = True, newline: bool = False) -> str:
    """"accessibility (max) [cases reached, of 3]"."""
    text = f"{objective} ({sense(objective)})"
    if unit:
        text += ("\n" if newline else " ") + f"[{objective_unit(study, objective)}]"
    return text


def variable_label(variable: Variable, *, newline: bool = False) -> str:
    """"block_y [m]" (the unit in brackets when the variable has one)."""
    if not variable.unit:
        return variable.name
    return f"{variable.name}{chr(10) if newline else ' '}[{variable.unit}]"


def design_label(label: str) -> str:
    """"knee point", "best accessibility" for a ``select_designs`` key."""
    if label == "knee":
        return "knee point"
    if label.startswith("best_"):
        return "best " + label[len("best_"):]
    return label.replace("_", " ")


def format_value(v: object) -> str:
    """A value as a designer reads it: ints and bools as they are, floats to 4 significant digits."""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


def save_figure(fig: Figure, path: str | Path, dpi: float = DPI) -> Path:
    """Write a figure as PNG through ``moo.folder.open_for_write`` (no link followed, a temporary
    file renamed into place); return the path."""
    path = Path(path)
    with open_for_write(path.parent, path.name) as fh:
        fig.savefig(fh, format="png", dpi=dpi)
    return path
