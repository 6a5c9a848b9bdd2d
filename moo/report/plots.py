"""Pictures of a study's results, as PNG files (matplotlib, no display needed).

``make_plots(result, folder)`` writes, for a :class:`moo.search.results.StudyResult`:

* ``objectives.png``: scatter matrix of the objectives, every evaluated design faint, the
  Pareto front highlighted, the selected designs marked;
* ``parallel.png``: parallel coordinates of the front, design variables then objectives, each
  axis normalised (variables by their bounds, objectives by their range over every evaluated
  design, drawn with *better upward*), each axis's end values printed;
* ``front_<a>_<b>.png``: the 2-D view of each chosen pair of objectives (default: every pair),
  with the pair's own non-dominated staircase;
* ``hypervolume.png``: hypervolume of the front by generation (``moo.search.indicators.hypervolume``);
* ``driver_<variable>.png``: each design variable against every objective (``moo.report.drivers``);
* ``design_<label>.png``: each selected design (``moo.report.decision.select_designs``) re-planned with
  ``moo.study.plan_design`` (deterministic given the study seed), one person per panel
  (:mod:`moo.report.pictures`): planar robots in their plane, mannequins in 3-D and from the side.

Objectives are always in their natural sense (``result.F``); their sense, units and wording
come from ``ergo.objectives``, and every label says the sense ("rula (min)").

Selected designs: ``moo.report.decision.select_designs`` (the knee rule lives there).

A design is named by its number, the archive's id (``StudyResult.number``, "design #108"), the
same in every plot, the report, ``cedo view``, ``front.csv`` and the command line.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ergo.objectives import signs, spec
from kinematics import draw
from kinematics.errors import check_choice, fail

from ..folder import make_dir, write_file
from ..search.indicators import HV_REFERENCE, non_dominated
from ..search.problem import DEFAULT_N_JOBS, cpu_count
from ..search.results import StudyResult
from ..space import VariableKind
from ..study import Study
from .decision import ideal_distance, labels_by_design, select_designs
from .drivers import plot_drivers
from .pictures import plot_design
from .style import (
    ALL_COLOUR,
    DPI,
    FRONT_COLOUR,
    design_label,
    format_value,
    objective_label,
    save_figure,
    sense,
    variable_label,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

def _design_text(result, index: int) -> tuple[str, str]:
    """(variables, objectives) of one design as one line each."""
    study = result.study
    design = result.designs[index]
    variables = ", ".join(f"{v.name} = {format_value(design[v.name])}{(' ' + v.unit) if v.unit else ''}"
                          for v in study.space.variables)
    objectives = ", ".join(f"{o} ({sense(o)}) = {format_value(float(f))}"
                           for o, f in zip(study.objectives, result.F[index], strict=True))
    return variables, objectives


def _pairs(result, pairs) -> list:
    objectives = list(result.study.objectives)
    if pairs is None:
        return [(a, b) for i, a in enumerate(objectives) for b in objectives[i + 1:]]
    out = []
    for pair in pairs:
        try:
            a, b = pair
        except (TypeError, ValueError):
            raise fail("pairs", pair, "expected pairs of objective names, e.g. ('accessibility', 'rula')") from None
        check_choice("objective", a, objectives)
        check_choice("objective", b, objectives)
        if a == b:
            raise fail("pairs", pair, "a pair needs two different objectives")
        out.append((a, b))
    return out


# --------------------------------------------------------------------------- figure helpers
def _figure(width: float, height: float) -> Figure:
    return draw.figure(width, height, DPI)


def _save(fig: Figure, path: str | Path) -> Path:
    return save_figure(fig, path)


def _limits(values: np.ndarray) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.06 * (hi - lo) if hi > lo else max(0.05 * abs(lo), 0.05)
    return lo - pad, hi + pad


def _mark_selected(ax, result, selected: dict, i: int, j: int | None, *, annotate: bool = False) -> None:
    """Mark the selected designs on an axis plotting objective j (x) against i (y)."""
    for index, labels in labels_by_design(selected).items():
        f = result.F[index]
        knee = "knee" in labels
        x, y = (f[j], f[i]) if j is not None else (f[i], 0)
        ax.plot(x, y, linestyle="none", marker="*" if knee else "D", ms=15 if knee else 7,
                mfc="gold" if knee else "none", mec="black", mew=1.0, zorder=5)
        if annotate:
            lo, hi = ax.get_xlim()
            right = x > lo + 0.6 * (hi - lo)
            ax.annotate(f"#{result.number(index)}" + (" knee" if knee else ""), (x, y), fontsize=7,
                        xytext=(-8 if right else 8, 7), textcoords="offset points", zorder=6,
                        ha="right" if right else "left",
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.75))


def _legend_handles(result, selected: dict):
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="none", marker="o", ms=5, color=ALL_COLOUR, alpha=0.6,
                      label=f"all evaluated designs ({len(result.X)})"),
               Line2D([], [], ls="none", marker="o", ms=7, color=FRONT_COLOUR, mec="black", mew=0.5,
                      label=f"Pareto front ({len(result.front)})")]
    if selected:
        handles.append(Line2D([], [], ls="none", marker="*", ms=13, mfc="gold", mec="black",
                              label=f"knee point (#{result.number(selected['knee'])})"))
        if len(selected) > 1:
            handles.append(Line2D([], [], ls="none", marker="D", ms=7, mfc="none", mec="black",
                                  label="best on an objective"))
    return handles


# --------------------------------------------------------------------------- the plots
def plot_objectives(result: StudyResult, path: str | Path) -> Path:
    """Scatter matrix of the objectives (lower triangle): every evaluated design faint, the
    front highlighted, the knee and the extremes marked."""
    study = result.study
    objectives = list(study.objectives)
    n = len(objectives)
    F = np.asarray(result.F, dtype=float)
    front = np.asarray(result.front, dtype=int)
    selected = select_designs(result)
    title = f"{study.name}: objectives of {len(F)} evaluated designs (Pareto front: {len(front)})"
    if n == 1:
        fig = _figure(6.5, 4.2)
        ax = fig.add_subplot(1, 1, 1)
        bins = min(20, max(5, len(F) // 2))
        ax.hist(F[:, 0], bins=bins, color=ALL_COLOUR, alpha=0.6, label=f"all evaluated designs ({len(F)})")
        ax.hist(F[front, 0], bins=bins, color=FRONT_COLOUR, alpha=0.9, label=f"best designs ({len(front)})")
        ax.set_xlabel(objective_label(study, objectives[0]))
        ax.set_ylabel("designs")
        ax.legend(fontsize=8)
        ax.set_title(title, fontsize=10)
        fig.tight_layout()
        return _save(fig, path)
    m = n - 1
    size = 3.1 if m > 1 else 5.5
    fig = _figure(size * m + 0.6, size * m + 0.5)
    lims = [_limits(F[:, k]) for k in range(n)]
    for r in range(m):                     # row r: objective r + 1 on y
        for c in range(m):                 # column c: objective c on x
            if c > r:
                continue
            i, j = r + 1, c
            ax = fig.add_subplot(m, m, r * m + c + 1)
            ax.scatter(F[:, j], F[:, i], s=14, color=ALL_COLOUR, alpha=0.45, lw=0, zorder=2)
            ax.scatter(F[front, j], F[front, i], s=30, color=FRONT_COLOUR, edgecolor="black", lw=0.5, zorder=3)
            _mark_selected(ax, result, selected, i, j)
            ax.set_xlim(*lims[j])
            ax.set_ylim(*lims[i])
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
            if r == m - 1:
                ax.set_xlabel(objective_label(study, objectives[j], newline=True), fontsize=8)
            if c == 0:
                ax.set_ylabel(objective_label(study, objectives[i], newline=True), fontsize=8)
    legend_loc = "upper right" if m > 1 else "best"
    if m > 1:
        fig.legend(handles=_legend_handles(result, selected), loc=legend_loc, fontsize=9, frameon=True,
                   bbox_to_anchor=(0.98, 0.93))
    else:
        fig.axes[0].legend(handles=_legend_handles(result, selected), fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)


def plot_parallel(result: StudyResult, path: str | Path) -> Path:
    """Parallel coordinates of the front: the design variables (normalised by their bounds),
    then the objectives (normalised by their range over every evaluated design, better up)."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D

    study = result.study
    space = study.space
    objectives = list(study.objectives)
    front = np.asarray(result.front, dtype=int)
    selected = select_designs(result)
    n_var, n_obj = len(space), len(objectives)
    n_axes = n_var + n_obj
    X = np.asarray(result.X, dtype=float)
    F = np.asarray(result.F, dtype=float)

    lows, highs, labels, ends = [], [], [], []
    for k, v in enumerate(space.variables):
        lows.append(space.xl[k])
        highs.append(space.xu[k])
        labels.append(variable_label(v, newline=True))
        if v.kind is VariableKind.CHOICE:
            ends.append((str(v.choices[0]), str(v.choices[-1])))
        else:
            ends.append((format_value(v.decode(space.xl[k])), format_value(v.decode(space.xu[k]))))
    for k, o in enumerate(objectives):
        lo, hi = float(F[:, k].min()), float(F[:, k].max())
        best, worst = (hi, lo) if spec(o).maximised else (lo, hi)
        lows.append(worst)
        highs.append(best)
        labels.append(objective_label(study, o, unit=False) + f"\n[{spec(o).unit}]\n(better up)")
        ends.append((format_value(worst), format_value(best)))

    def normalise(rows_X, rows_F) -> np.ndarray:
        values = np.hstack([rows_X, rows_F])
        lo, hi = np.array(lows, dtype=float), np.array(highs, dtype=float)
        span = hi - lo
        safe = np.where(span != 0, span, 1.0)
        return np.where(span != 0, (values - lo) / safe, 0.5)

    Z = normalise(X[front], F[front])
    d = ideal_distance(result)
    cmap = colormaps["viridis_r"]
    d_lo = float(d.min()) if len(d) else 0.0
    d_hi = float(d.max()) if len(d) else 1.0
    norm = Normalize(vmin=d_lo, vmax=d_hi if d_hi > d_lo else d_lo + 1.0)

    fig = _figure(max(7.0, 1.45 * n_axes + 2.2), 5.6)
    ax = fig.add_subplot(1, 1, 1)
    xs = np.arange(n_axes)
    ax.axvspan(n_var - 0.5, n_axes - 0.5, color="#f3efe4", zorder=0)
    ax.text((n_var - 1) / 2, 1.13, "design variables", ha="center", fontsize=9, style="italic")
    ax.text(n_var + (n_obj - 1) / 2, 1.13, "objectives", ha="center", fontsize=9, style="italic")
    for k in xs:
        ax.axvline(k, color="black", lw=0.8, zorder=1)
        box = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85)
        ax.text(k + 0.06, -0.05, ends[k][0], ha="left", va="top", fontsize=7, bbox=box, zorder=6)
        ax.text(k + 0.06, 1.05, ends[k][1], ha="left", va="bottom", fontsize=7, bbox=box, zorder=6)
    groups = labels_by_design(selected)
    for row, index in enumerate(front):
        if index in groups:
            continue
        ax.plot(xs, Z[row], color=cmap(norm(d[row])), lw=1.3, alpha=0.8, zorder=2)
    handles = []
    for index, names in groups.items():
        row = int(np.flatnonzero(front == index)[0])
        knee = "knee" in names
        colour = "black" if knee else cmap(norm(d[row]))
        ax.plot(xs, Z[row], color=colour, lw=3.0 if knee else 2.2, ls="-" if knee else "--", zorder=4,
                marker="*" if knee else "D", ms=11 if knee else 5, mfc="gold" if knee else colour, mec="black")
        handles.append(Line2D([], [], color=colour, lw=3.0 if knee else 2.2, ls="-" if knee else "--",
                              marker="*" if knee else "D", ms=11 if knee else 5, mfc="gold" if knee else colour,
                              mec="black",
                              label=f"#{result.number(index)}: " + ", ".join(design_label(n) for n in names)))
    ax.set_xticks(xs)
    ax.set_xticklabels(labels, fontsize=8)
    ax.tick_params(axis="x", length=0, pad=14)
    ax.set_yticks([0, 0.5, 1])
    ax.set_yticklabels(["low / worst", "", "high / best"], fontsize=7)
    ax.set_ylim(-0.12, 1.2)
    ax.set_xlim(-0.5, n_axes - 0.5)
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    from matplotlib.cm import ScalarMappable

    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, pad=0.02, fraction=0.04)
    bar.set_label("distance to the ideal point\n(objectives scaled over the front)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.2), ncol=min(3, len(handles)),
                  frameon=False)
    ax.set_title(f"{study.name}: the {len(front)} designs of the Pareto front "
                 f"(each axis normalised; axis end values printed)", fontsize=10, pad=26)
    fig.tight_layout()
    return _save(fig, path)


def _staircase(Fm2: np.ndarray) -> np.ndarray:
    """The non-dominated staircase (minimised, 2 columns) of a set of points, (K, 2)."""
    nd = non_dominated(Fm2)
    P = Fm2[nd]
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    pts = [P[0]]
    for p in P[1:]:
        pts.append([p[0], pts[-1][1]])
        pts.append(p)
    return np.array(pts)


def plot_front_pair(result: StudyResult, a: str, b: str, path: str | Path) -> Path:
    """The 2-D view of objectives a (x) and b (y): every design, the study's front, the
    non-dominated staircase of this pair alone, the selected designs named."""
    study = result.study
    objectives = list(study.objectives)
    check_choice("objective", a, objectives)
    check_choice("objective", b, objectives)
    ia, ib = objectives.index(a), objectives.index(b)
    F = np.asarray(result.F, dtype=float)
    front = np.asarray(result.front, dtype=int)
    selected = select_designs(result)
    fig = _figure(6.8, 5.8)
    ax = fig.add_subplot(1, 1, 1)
    sign = signs([a, b])
    up_a, up_b = spec(a).maximised, spec(b).maximised
    stairs = _staircase(F[:, [ia, ib]] * sign) * sign
    ax.plot(stairs[:, 0], stairs[:, 1], color="#444444", ls="--", lw=1.0, zorder=2,
            label="non-dominated for these two objectives")
    ax.scatter(F[:, ia], F[:, ib], s=18, color=ALL_COLOUR, alpha=0.5, lw=0, zorder=2,
               label=f"all evaluated designs ({len(F)})")
    ax.scatter(F[front, ia], F[front, ib], s=36, color=FRONT_COLOUR, edgecolor="black", lw=0.5, zorder=3,
               label=f"Pareto front, all objectives ({len(front)})")
    ax.set_xlim(*_limits(F[:, ia]))
    ax.set_ylim(*_limits(F[:, ib]))
    _mark_selected(ax, result, selected, ib, ia, annotate=True)
    arrow = {(True, True): "\u2197", (True, False): "\u2198", (False, True): "\u2196", (False, False): "\u2199"}[
        (up_a, up_b)]
    corner_x = 0.97 if up_a else 0.03
    corner_y = 0.97 if up_b else 0.03
    ax.text(corner_x, corner_y, f"better {arrow}", transform=ax.transAxes, fontsize=10, weight="bold",
            color="#2a7a2a", ha="right" if up_a else "left", va="top" if up_b else "bottom")
    ax.set_xlabel(objective_label(study, a))
    ax.set_ylabel(objective_label(study, b))
    ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D

    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], ls="none", marker="*", ms=12, mfc="gold", mec="black", label="knee point"),
                Line2D([], [], ls="none", marker="D", ms=6, mfc="none", mec="black", label="best on an objective")]
    ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    ax.set_title(f"{study.name}: {a} ({sense(a)}) against {b} ({sense(b)})", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_hypervolume(result: StudyResult, path: str | Path) -> Path:
    """Hypervolume of the front by generation, and the front's size."""
    study = result.study
    history = list(result.history or [])
    fig = _figure(6.8, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    if not history:
        ax.text(0.5, 0.5, "no generation history in this result\n(study.json missing or empty)",
                ha="center", va="center", transform=ax.transAxes)
    else:
        g = [h["generation"] for h in history]
        hv = [h["hypervolume"] for h in history]
        size = [h["front_size"] for h in history]
        twin = ax.twinx()
        twin.bar(g, size, color="#cfd8e3", width=0.6, zorder=0, label="front size")
        twin.set_ylabel("front size [designs]", color="#5f7590")
        twin.tick_params(axis="y", colors="#5f7590")
        twin.set_ylim(0, max(size) * 2.2 if size else 1)
        ax.set_zorder(twin.get_zorder() + 1)
        ax.patch.set_visible(False)
        ax.plot(g, hv, "-o", color="#1f4e8c", lw=2, ms=5, label="hypervolume")
        ax.set_xticks(g if len(g) <= 20 else np.unique(np.linspace(min(g), max(g), 11).round().astype(int)))
        lines = ax.get_legend_handles_labels()
        bars = twin.get_legend_handles_labels()
        ax.legend(lines[0] + bars[0], lines[1] + bars[1], fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
    ax.set_xlabel("generation")
    ax.set_ylabel(f"hypervolume [objectives normalised,\nreference {HV_REFERENCE} per axis]")
    ax.set_title(f"{study.name}: hypervolume of the front by generation (higher is better)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


# --------------------------------------------------------------------------- all of them
def make_plots(result: StudyResult, folder: str | Path | None = None, *,
               pairs: Sequence[tuple[str, str]] | None = None, designs: bool = True,
               n_jobs: int | None = None) -> list[Path]:
    """Write every plot of a result as PNG files into ``folder``; return their paths.

    Parameters
    ----------
    result : moo.search.results.StudyResult
    folder : the directory that receives the files (created if missing); default
        ``result.out / "plots"``
    pairs : objective pairs for the 2-D fronts, e.g. [("accessibility", "rula")]; default
        every pair
    designs : also re-plan and draw the selected designs (``select_designs``); a result read
        without the study's code (a ``StudySummary``) is never re-planned: the pictures of the
        selected designs already in ``folder`` (or in ``result.out / "plots"``) are kept
    n_jobs : processes that re-plan and draw the design pictures while this one draws the
        others (the run's loky workers, when they are still up); default 2, at most the CPUs;
        1 draws everything here. The pictures are the same either way.

    Returns
    -------
    list of Path: objectives.png, parallel.png, front_<a>_<b>.png..., hypervolume.png,
    driver_<variable>.png for each design variable (``moo.report.drivers``), then design_<label>.png
    for each label of ``select_designs`` (labels naming one design share one planning; each
    label still gets its file).
    """
    if folder is None:
        if result.out is None:
            raise fail("folder", None, "this result has no results folder: say where the plots go")
        folder = Path(result.out) / "plots"
    folder = Path(folder)
    if folder.exists() and not folder.is_dir() and not folder.is_symlink():
        raise fail("folder", str(folder), "expected a directory (it exists and is a file)")
    if result.out is not None and folder.parent.resolve() == Path(result.out).resolve():
        folder = make_dir(result.out, folder.name)      # refuses a plots/ that is a link
    else:
        folder = make_dir(folder.parent, folder.name)
    chosen = _pairs(result, pairs)
    drawing = _start_designs(result, folder, n_jobs) if designs and isinstance(result.study, Study) else None
    paths = [plot_objectives(result, folder / "objectives.png"), plot_parallel(result, folder / "parallel.png")]
    for a, b in chosen:
        paths.append(plot_front_pair(result, a, b, folder / f"front_{a}_{b}.png"))
    paths.append(plot_hypervolume(result, folder / "hypervolume.png"))
    paths += plot_drivers(result, folder)
    if not isinstance(result.study, Study):
        return paths + _kept_designs(result, folder)
    if drawing is not None:
        for labels, first in drawing:
            paths.append(first)
            for label in labels[1:]:
                copy = folder / f"design_{label}.png"
                write_file(folder, copy.name, first.read_bytes())
                paths.append(copy)
    return paths


def _start_designs(result: StudyResult, folder: Path, n_jobs: int | None):
    """(labels, picture path) of each selected design, in ``select_designs``' order: an iterator
    whose pictures are drawn, on ``n_jobs`` worker processes, from now on while the caller draws
    the other plots (a design's picture, re-planned and drawn, takes seconds; the others less)."""
    chosen = list(labels_by_design(select_designs(result)).items())
    jobs = [(plot_design, (result, index, folder / f"design_{labels[0]}.png"), {"labels": labels})
            for index, labels in chosen]
    n_jobs = min(DEFAULT_N_JOBS if n_jobs is None else int(n_jobs), cpu_count(), len(jobs))
    if n_jobs <= 1:
        return ((labels, func(*args, **kwargs)) for (_, labels), (func, args, kwargs) in zip(chosen, jobs, strict=True))
    from joblib import Parallel

    # a generator: joblib dispatches the first tasks now and keeps the order
    drawn = Parallel(n_jobs=n_jobs, return_as="generator")(jobs)
    return zip((labels for _, labels in chosen), drawn, strict=True)


def _kept_designs(result: StudyResult, folder: Path) -> list[Path]:
    """The pictures of the selected designs that the run drew, where they exist."""
    places = [folder] + ([Path(result.out) / "plots"] if result.out is not None else [])
    kept = []
    for label in select_designs(result):
        found = [p / f"design_{label}.png" for p in places if (p / f"design_{label}.png").is_file()]
        kept += found[:1]
    return kept
