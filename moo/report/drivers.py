"""How each design variable drives each objective: one PNG per variable (matplotlib).

``plot_drivers(result, folder)`` writes ``driver_<variable>.png`` for every design variable:
the variable on the x axis (its unit; a choice variable's choices as ticks), one panel per
objective (natural sense, its label saying max or min), every evaluated design that did not fail in grey,
the front highlighted, the front designs that everyone reaches ringed, and the span those
designs take shaded (``moo.report.decision.front_spans``). Each panel's title gives the Spearman rank
correlation over the evaluated designs between the variable and the objective, "better with
better" (``moo.report.decision``): positive when a larger value goes with a better objective.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kinematics import draw
from kinematics.errors import fail

from ..search.results import StudyResult
from ..space import VariableKind
from .decision import better_up, everyone_reaches, front_spans, rho_text, spearman_matrix, valid_rows
from .style import ALL_COLOUR, DPI, FRONT_COLOUR, objective_label, save_figure, variable_label

DRIVER = "driver_{name}.png"
SPAN_COLOUR = "#2ca02c"


def _x(result: StudyResult, k: int) -> np.ndarray:
    """(E,) the designs' values of variable k as plotted (a choice or an integer rounded)."""
    x = np.asarray(result.X, dtype=float)[:, k]
    return x if result.study.space.variables[k].kind is VariableKind.REAL else np.round(x)


def plot_driver(result: StudyResult, name: str, path: str | Path) -> Path:
    """One variable against every objective, a panel each (module docstring)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    study = result.study
    space = study.space
    if name not in space.names:
        raise fail("design variable", name, "allowed: " + ", ".join(space.names))
    k = space.names.index(name)
    variable = space.variables[k]
    valid = valid_rows(result)
    x, F = _x(result, k), np.asarray(result.F, dtype=float)
    front = np.array([int(i) for i in result.front if valid[int(i)]], dtype=int)
    fits = everyone_reaches(result)
    ringed = front[fits[front]] if fits is not None and len(front) else np.zeros(0, dtype=int)
    span = next((s for s in front_spans(result) if s.variable.name == name), None)
    rho = spearman_matrix(np.column_stack([x[valid], better_up(study, F[valid])]))[0, 1:]
    objectives = list(study.objectives)
    n = len(objectives)
    cols = 2 if n == 4 else min(n, 3)
    rows = -(-n // cols)
    fig = draw.figure(3.9 * cols + 0.4, 3.3 * rows + 1.1, DPI)
    for j, o in enumerate(objectives):
        ax = fig.add_subplot(rows, cols, j + 1)
        if span is not None and variable.kind is not VariableKind.CHOICE:
            lo, hi = min(span.values), max(span.values)
            width = max(hi - lo, 0.004 * (variable.high - variable.low))     # one design still shows
            ax.axvspan(lo - (width - (hi - lo)) / 2, hi + (width - (hi - lo)) / 2, color=SPAN_COLOUR, alpha=0.15,
                       lw=0, zorder=1)
        ax.scatter(x[valid], F[valid, j], s=14, color=ALL_COLOUR, alpha=0.5, lw=0, zorder=2)
        ax.scatter(x[front], F[front, j], s=30, color=FRONT_COLOUR, edgecolor="black", lw=0.5, zorder=3)
        ax.scatter(x[ringed], F[ringed, j], s=90, facecolor="none", edgecolor=SPAN_COLOUR, lw=1.6, zorder=4)
        ax.set_xlim(variable.low - 0.04 * (variable.high - variable.low),
                    variable.high + 0.04 * (variable.high - variable.low))
        if variable.kind is VariableKind.CHOICE:
            ax.set_xticks(range(len(variable.choices)), [str(c) for c in variable.choices])
        ax.set_xlabel(variable_label(variable), fontsize=8)
        ax.set_ylabel(objective_label(study, o, newline=True), fontsize=8)
        if variable.kind is not VariableKind.CHOICE:
            ax.set_title(f"\u03c1 {rho_text(rho[j])} (larger {name}, better {o})", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    handles = [Line2D([], [], ls="none", marker="o", ms=5, color=ALL_COLOUR, alpha=0.6,
                      label=f"evaluated designs ({int(valid.sum())})"),
               Line2D([], [], ls="none", marker="o", ms=7, color=FRONT_COLOUR, mec="black", mew=0.5,
                      label=f"Pareto front ({len(front)})"),
               Line2D([], [], ls="none", marker="o", ms=10, mfc="none", mec=SPAN_COLOUR, mew=1.6,
                      label=f"front designs everyone reaches ({len(ringed)})")]
    if span is not None and variable.kind is not VariableKind.CHOICE:
        handles.append(Patch(color=SPAN_COLOUR, alpha=0.15, label=f"their span: {span.text}"))
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(f"{study.name}: how {name} drives each objective", fontsize=10)
    fig.tight_layout(rect=(0, 0.7 / fig.get_figheight(), 1, 1 - 0.35 / fig.get_figheight()))
    return save_figure(fig, path)


def plot_drivers(result: StudyResult, folder: str | Path) -> list[Path]:
    """``driver_<variable>.png`` for every design variable, in the design space's order."""
    folder = Path(folder)
    return [plot_driver(result, name, folder / DRIVER.format(name=name)) for name in result.study.space.names]
