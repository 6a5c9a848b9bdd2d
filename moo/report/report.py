"""One self-contained HTML page that tells a designer what a run found.

``write_report(result)`` writes ``out/report.html``: it loads nothing from anywhere. The PNG
plots of :mod:`moo.report.plots` are embedded as base64 data URIs (in 256 colours when that is
smaller, :func:`moo.report.embed.page_png`), the interactive front is made with plotly and carries the
whole of plotly.js inline (no CDN; each design's hover text once, :func:`moo.report.embed.front_html`),
the knee's 3-D replay carries its small WebGL viewer inline (:mod:`moo.report.replay3d`), and the
style sheet is inline. Nothing is embedded twice. The page holds

* a summary: study, description, seed, population, tasks, objectives (with their sense),
  design variables, search settings, evaluations, front size, hypervolume, run time, versions;
* the interactive front: every evaluated design and the front, each pair of objectives, the
  hover giving a design's variables and objectives;
* the plots: scatter matrix, parallel coordinates, 2-D fronts, hypervolume by generation;
* the decision aids (:mod:`moo.report.decision_page`): which objectives conflict (rank correlations,
  better with better), the span of each variable over the front designs everyone reaches, and
  one plot per variable of how it drives each objective;
* the selected designs (the knee and the extremes, ``moo.report.decision.select_designs``) with their
  pictures, re-planned with the study seed;
* the 3-D replay of the knee design: its scene and its people playing their planned
  trajectories (timeline, play/pause, one person or all, one task or all, orbit and zoom);
* every front design: its variables, objectives and the breakdown per (mannequin, task): who
  did not reach and why, RULA and the body part that drove it, the joint that fatigued most,
  whether the target was seen, which interventions fired.

All text from the study (names, labels, descriptions) is HTML-escaped. A tiny inline script
counts script errors and records the count on ``<body data-cedo-errors="N">`` when the page has
loaded, so a headless browser can tell that the page rendered cleanly.

``report_from_folder(out)`` rebuilds the result of a run from its archive alone
(``moo.search.results.result_from_archive``; the study described by the record the run stored, a
``moo.summary.StudySummary``) and writes its report, embedding the design pictures the run
drew; given the study (``report_from_folder(out, study)``), it re-plans them.
"""

from __future__ import annotations

import datetime as _dt
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ergo.objectives import spec
from kinematics.errors import fail

from ..folder import check_folder, write_file
from ..search.algorithms import label
from ..search.indicators import HV_REFERENCE, hypervolume, minimised
from ..search.results import StudyResult, accommodation_line, reach_rule, result_from_archive, versions
from ..space import VariableKind
from ..study import Study
from ..summary import StudySummary, member_text
from .again import objectives_again
from .breakdown import ACTION_LEVEL_TEXT, BUDGET_FIELDS, STATUS_TEXT, breakdown_html, budget_warning
from .decision import labels_by_design, select_designs
from .decision_page import decision_section
from .designs import front_section, selected_section
from .display import RoundedCheck, objective_text, rounded_check, rounded_job, value_text
from .embed import front_html
from .incidents import incidents_html
from .noise import NoiseBand, band_jobs, noise_band
from .page import esc, img, table
from .plots import make_plots
from .replay3d import make_replay, replay_html
from .style import design_label, format_value, objective_label, objective_unit, sense

if TYPE_CHECKING:
    import plotly.graph_objects as go

REPORT = "report.html"

# what moo.report (and 0.1's module of that name) imports from here
__all__ = ["ACTION_LEVEL_TEXT", "BUDGET_FIELDS", "ERROR_PROBE", "HV_REFERENCE", "REPORT", "STATUS_TEXT", "STYLE",
           "breakdown_html", "budget_warning", "interactive_front", "render_html", "report_from_folder", "write_report"]


ERROR_PROBE = """<script>
(function () {
  var errors = [];
  function record(message) {
    errors.push(String(message));
    if (document.body) { document.body.dataset.cedoErrors = String(errors.length); }
  }
  window.addEventListener("error", function (e) {
    record(e.message || ("failed to load " + ((e.target && (e.target.src || e.target.href)) || "a resource")));
  }, true);
  window.addEventListener("unhandledrejection", function (e) { record(e.reason); });
  window.addEventListener("load", function () {
    document.body.dataset.cedoErrors = String(errors.length);
    document.body.dataset.cedoErrorMessages = errors.join(" | ");
    document.body.dataset.cedoPlots = String(document.querySelectorAll(".plot-container .main-svg").length);
    document.body.dataset.cedoLoaded = "1";
  });
})();
</script>"""

STYLE = """<style>
:root { --ink: #1d2733; --muted: #5b6776; --line: #e1e5ea; --bad: #fde6e6; --warn: #fff3d1; --good: #e6f4ea; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #f4f6f8;
       font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", Arial, sans-serif; }
header { background: #1f3b57; color: #fff; padding: 18px 32px 12px; }
header h1 { margin: 0 0 4px; font-size: 24px; font-weight: 600; }
header p { margin: 2px 0; color: #d5e0ec; }
header .facts { margin-top: 8px; font-size: 13px; color: #fff; }
header .facts span { display: inline-block; margin-right: 18px; }
nav { background: #17304a; padding: 6px 32px; position: sticky; top: 0; z-index: 10; }
nav a { color: #cfe0f3; margin-right: 18px; text-decoration: none; font-size: 13px; }
nav a:hover { color: #fff; text-decoration: underline; }
main { max-width: 1280px; margin: 0 auto; padding: 4px 24px 48px; }
section { background: #fff; border-radius: 8px; box-shadow: 0 1px 3px rgba(0,0,0,.08);
          padding: 14px 24px 18px; margin: 18px 0; }
h2 { font-size: 19px; margin: 4px 0 10px; border-bottom: 2px solid #1f3b57; padding-bottom: 4px; }
h3 { font-size: 16px; margin: 18px 0 6px; }
p.note, .note { color: var(--muted); font-size: 13px; }
p.noise { border-left: 3px solid #c77c00; padding: 2px 0 2px 8px; font-size: 14px; }
table { border-collapse: collapse; font-size: 13px; margin: 6px 0 10px; }
th, td { border-bottom: 1px solid var(--line); padding: 4px 9px; text-align: left; vertical-align: top; }
th { background: #eef2f6; font-weight: 600; }
table.kv th { background: none; color: var(--muted); font-weight: 500; white-space: nowrap; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.bad td { background: var(--bad); }
td.bad { background: var(--bad); }
td.warn { background: var(--warn); }
p.warning { background: var(--warn); border-left: 4px solid #d9a400; padding: 6px 10px; margin: 6px 0; }
td.good { background: var(--good); }
tr.selected td { font-weight: 600; }
.scroll { overflow-x: auto; }
.tag { display: inline-block; padding: 0 7px; border-radius: 9px; font-size: 12px; margin: 0 3px 2px 0;
       background: #e5ecf4; color: #1f3b57; white-space: nowrap; }
.tag.knee { background: #ffd84d; color: #3b2f00; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr)); gap: 12px; }
figure { margin: 8px 0; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); border-radius: 4px; }
figcaption { color: var(--muted); font-size: 12px; }
details { margin: 6px 0 12px; border: 1px solid var(--line); border-radius: 6px; padding: 4px 12px; }
details > summary { cursor: pointer; font-weight: 600; padding: 4px 0; }
.why { margin: 4px 0 6px; }
.why li { margin: 1px 0; }
.cedo-replay canvas { display: block; width: 100%; height: 540px; border: 1px solid var(--line); border-radius: 4px;
                      touch-action: none; cursor: grab; }
.cedo-replay-controls { display: flex; flex-wrap: wrap; align-items: center; gap: 6px 12px; margin: 8px 0 4px; }
.cedo-replay-frame { flex: 1 1 260px; }
.cedo-replay-legend { font-size: 12px; }
footer { color: var(--muted); font-size: 12px; text-align: center; padding: 12px; }
</style>"""


# --------------------------------------------------------------------------- formatting
def _range_cell(values: np.ndarray) -> str:
    """A table cell "low \u2013 high" of some values."""
    return f'<td class="num">{esc(format_value(values.min()))} \u2013 {esc(format_value(values.max()))}</td>'


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text)


def _kv(rows: Sequence[tuple[str, str]]) -> str:
    return ('<table class="kv"><tbody>' + "".join(f"<tr><th>{esc(k)}</th><td>{v}</td></tr>" for k, v in rows)
            + "</tbody></table>")


# --------------------------------------------------------------------------- sections
def _design_hover(result, index: int, labels: Sequence[str], on_front: bool) -> str:
    study = result.study
    design = result.designs[index]
    lines = [f"<b>design #{result.number(index)}</b>" + (" (Pareto front)" if on_front else "")]
    if labels:
        lines.append(esc(", ".join(design_label(n) for n in labels)))
    for v in study.space.variables:
        lines.append(esc(f"{v.name} = {value_text(v, design[v.name])}"))
    for o, f in zip(study.objectives, result.F[index], strict=True):
        lines.append(esc(f"{o} ({sense(o)}) = {objective_text(f)}"))
    cases = result.breakdowns[index] if index < len(result.breakdowns) else []
    if cases:
        lines.append(esc(f"reached: {sum(bool(c.get('reached')) for c in cases)} of {len(cases)}"))
    return "<br>".join(lines)


def _axis_title(study: Study | StudySummary, objective: str) -> str:
    """"rula (min) [score 1-7]": the objective, its sense and its short unit."""
    return f"{objective_label(study, objective, unit=False)} [{spec(objective).unit}]"


def interactive_front(result: StudyResult) -> go.Figure:
    """A plotly figure: each pair of objectives (lower triangle), every evaluated design faint,
    the front, the selected designs; the hover shows a design's variables and objectives."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    study = result.study
    objectives = list(study.objectives)
    n = len(objectives)
    F = np.asarray(result.F, dtype=float)
    front = set(int(i) for i in result.front)
    selected = select_designs(result)
    groups = labels_by_design(selected)
    everyone = list(range(len(F)))
    rest = [i for i in everyone if i not in front]
    knee = [selected["knee"]] if selected else []
    extremes = [i for i in groups if i not in knee]
    text = {i: _design_hover(result, i, groups.get(i, []), i in front) for i in everyone}
    sets = [("all other evaluated designs", rest, dict(color="rgba(120,120,120,0.45)", size=6)),
            ("Pareto front", sorted(front), dict(color="#d62728", size=9, line=dict(color="black", width=0.6))),
            ("best on an objective", extremes,
             dict(color="rgba(0,0,0,0)", size=12, symbol="diamond", line=dict(color="black", width=1.5))),
            ("knee point", knee, dict(color="gold", size=16, symbol="star", line=dict(color="black", width=1)))]
    if n == 1:
        fig = go.Figure()
        for name, idx, marker in sets:
            fig.add_trace(go.Scatter(x=[F[i, 0] for i in idx], y=[result.number(i) for i in idx], mode="markers",
                                     name=name, marker=marker,
                                     text=[text[i] for i in idx], hovertemplate="%{text}<extra></extra>"))
        fig.update_xaxes(title_text=esc(objective_label(study, objectives[0])))
        fig.update_yaxes(title_text="design #")
        height = 480
    else:
        m = n - 1
        specs = [[{} if c <= r else None for c in range(m)] for r in range(m)]
        fig = make_subplots(rows=m, cols=m, specs=specs, horizontal_spacing=0.06, vertical_spacing=0.07)
        for r in range(m):
            for c in range(r + 1):
                i, j = r + 1, c
                for name, idx, marker in sets:
                    fig.add_trace(go.Scatter(
                        x=[F[d, j] for d in idx], y=[F[d, i] for d in idx], mode="markers", name=name,
                        legendgroup=name, showlegend=(r == 0 and c == 0), marker=marker,
                        text=[text[d] for d in idx], hovertemplate="%{text}<extra></extra>"), row=r + 1, col=c + 1)
                if r == m - 1:
                    fig.update_xaxes(title_text=esc(_axis_title(study, objectives[j])),
                                     row=r + 1, col=c + 1)
                if c == 0:
                    fig.update_yaxes(title_text=esc(_axis_title(study, objectives[i])),
                                     row=r + 1, col=c + 1)
        height = 260 * m + 160
    fig.update_layout(template="plotly_white", height=height, hovermode="closest",
                      margin=dict(l=70, r=20, t=70, b=60),
                      title=dict(text=esc(f"{study.name}: hover a point for the design's variables and objectives; "
                                          "click a legend entry to hide a group"), font=dict(size=13)),
                      legend=dict(orientation="h", yanchor="bottom", y=1.01, xanchor="left", x=0))
    return fig


def _summary(result: StudyResult) -> str:
    study = result.study
    cfg = result.config or {}
    people = [member_text(m) for m in study.members]
    hv = result.history[-1]["hypervolume"] if result.history else None
    if hv is None and len(result.front):
        hv = hypervolume(study, minimised(study, result.F[result.front]))
    front_hv = "\u2014" if hv is None else (f"{hv:.4f} (objectives normalised to their natural ranges, "
                                            f"reference {HV_REFERENCE} per axis)")
    generations = len(result.history) if result.history else cfg.get("n_gen")
    facts = [
        ("study", esc(study.name)),
        ("description", esc(study.description or "\u2014")),
        ("seed", esc(result.seed)),
        ("population", esc("; ".join(people))),
        ("evaluations", esc(len(result.X))),
        ("Pareto front", esc(f"{len(result.front)} designs")),
        ("hypervolume", esc(front_hv)),
        ("search", esc(f"{label(cfg.get('algorithm', 'nsga2'))}, population {cfg.get('pop_size', '?')}, "
                       f"{generations} generations, "
                       f"n_jobs {cfg.get('n_jobs') if cfg.get('n_jobs') is not None else 'default'}, "
                       f"backend {cfg.get('backend') or 'loky'}")),
        ("run time", esc(f"{result.seconds:.1f} s")),
        ("aggregate over reached cases", esc(study.evaluation.aggregate)),
        ("reach", esc(reach_rule(result))),
        ("accommodation", esc(accommodation_line(result))),
        ("results folder", esc(result.out if result.out is not None else "\u2014")),
        ("study reference", esc(cfg.get("study_ref") or "\u2014")),
        ("versions", esc(", ".join(f"{k} {v}" for k, v in (result.versions or {}).items() if v))),
    ]
    tasks = []
    for t in study.tasks:
        if t.target is None:
            target = "\u2014 (a task of looking)"
        elif isinstance(t.target, str):
            target = t.target
        else:
            target = "(" + ", ".join(f"{float(v):.3g}" for v in t.target) + ") m"
        gaze = "\u2014" if t.gaze is None else (t.gaze if isinstance(t.gaze, str) else
                                                 "(" + ", ".join(f"{float(v):.3g}" for v in t.gaze) + ") m")
        tasks.append([esc(t.name), esc(t.effector), esc(target), esc(gaze), f'<td class="num">{t.load_kg:g}</td>',
                      f'<td class="num">{t.hold_s:g}</td>', esc(t.posture),
                      esc("all joints" if t.active is None else ", ".join(map(str, t.active)))])
    F = np.asarray(result.F, dtype=float)
    front = np.asarray(result.front, dtype=int)
    objectives = []
    for k, o in enumerate(study.objectives):
        objectives.append([esc(o), esc(spec(o).sense.verb), esc(objective_unit(study, o)),
                           _range_cell(F[:, k]), _range_cell(F[front, k])])
    variables = []
    for v in study.space.variables:
        if v.kind is VariableKind.CHOICE:
            span = ", ".join(map(str, v.choices))
        else:
            span = f"{format_value(v.low)} \u2013 {format_value(v.high)}"
        variables.append([esc(v.name), esc(v.kind), esc(span), esc(v.unit or "\u2014")])
    return ('<section id="summary"><h2>Summary</h2>' + _kv(facts)
            + "<h3>Tasks</h3>" + table(["task", "effector", "target", "gaze", "load [kg]", "hold [s]", "posture",
                                         "active joints"], tasks)
            + "<h3>Objectives</h3>" + table(["objective", "sense", "unit", "range, all designs", "range, front"],
                                            objectives)
            + "<h3>Design variables</h3>" + table(["variable", "kind", "bounds / choices", "unit"], variables)
            + "</section>")


def _plots_section(result, files: dict) -> str:
    parts = ['<section id="plots"><h2>Plots</h2>']
    captions = {
        "objectives.png": "Scatter matrix of the objectives: every evaluated design (grey), the Pareto front (red), "
                          "the knee point (star) and the designs best on one objective (diamonds).",
        "parallel.png": "Parallel coordinates of the front: design variables normalised by their bounds, objectives "
                        "by their range over every evaluated design, better upward; each axis's end values printed.",
        "hypervolume.png": "Hypervolume of the front by generation (higher is better) and the front's size.",
    }
    for name in ("objectives.png", "parallel.png"):
        if name in files:
            parts.append(f"<figure>{img(files[name], name)}<figcaption>{esc(captions[name])}</figcaption></figure>")
    fronts = sorted(n for n in files if n.startswith("front_"))
    if fronts:
        parts.append("<h3>Pairs of objectives</h3><p class=\"note\">Each pair on its own: the dashed staircase joins "
                     "the designs no other design beats on both; red points are on the front of all objectives.</p>"
                     '<div class="grid">')
        for name in fronts:
            parts.append(f"<figure>{img(files[name], name)}</figure>")
        parts.append("</div>")
    if "hypervolume.png" in files:
        parts.append(f"<h3>Convergence</h3><figure>{img(files['hypervolume.png'], 'hypervolume')}"
                     f"<figcaption>{esc(captions['hypervolume.png'])}</figcaption></figure>")
    parts.append("</section>")
    return "".join(parts)


def _replay_section(result, replay: Path | None) -> str:
    parts = ['<section id="replay"><h2>3-D replay of the knee design</h2>']
    if replay is None:
        why = ("the run has no Pareto front" if not len(result.front) else
               "the results folder holds no replay, and drawing one re-plans the design, which needs the study's "
               "code (cedo report --study FILE_OR_NAME)")
        parts.append(f'<p class="note">No replay: {esc(why)}.</p>')
    else:
        parts.append('<p class="note">The knee design re-planned with the study seed, as in its picture: the scene '
                     "(see-through) and each person playing the planned trajectory, the effector's path so far, the "
                     "targets and the lines of sight. Choose one person or everyone, one task or all; drag to orbit, "
                     "shift-drag or right-drag to pan, the wheel zooms, a double-click resets the view. Drawn in the "
                     "page (WebGL), with nothing loaded.</p>" + replay_html(replay))
    parts.append("</section>")
    return "".join(parts)


# --------------------------------------------------------------------------- the page
def render_html(result: StudyResult, plots: Sequence[Path], replay: Path | None = None,
                checks: Mapping[int, RoundedCheck] | None = None, band: NoiseBand | None = None) -> str:
    """The report page for a result, its PNG plots (files named as ``moo.report.plots.make_plots``
    names them), the knee's replay file (``moo.report.replay3d.make_replay``), if any, the
    selected designs' rounded values evaluated again (``moo.report.display.rounded_check``, by row
    of X) and the knee's noise band (``moo.report.noise.noise_band``), if any."""
    import plotly

    study = result.study
    files = {Path(p).name: Path(p) for p in plots}
    interactive = front_html(interactive_front(result), _slug(study.name) + "_front")
    hv = result.history[-1]["hypervolume"] if result.history else None
    facts = [f"seed {result.seed}", f"{len(result.X)} evaluations", f"front of {len(result.front)} designs"]
    if hv is not None:
        facts.append(f"hypervolume {hv:.4f}")
    facts.append(f"run time {result.seconds:.1f} s")
    cedo_version = versions().get("cedo") or "(not installed)"
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    page = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(f'cedo report: {study.name}')}</title>", '<meta name="generator" content="cedo">',
        ERROR_PROBE, STYLE, "</head><body>",
        f"<header><h1>{esc(study.name)}</h1><p>{esc(study.description or '')}</p>"
        f'<p class="facts">' + "".join(f"<span>{esc(f)}</span>" for f in facts) + "</p></header>",
        '<nav><a href="#summary">Summary</a><a href="#interactive">Interactive front</a><a href="#plots">Plots</a>'
        '<a href="#decision">Decision aids</a><a href="#selected">Selected designs</a><a href="#replay">3-D replay</a>'
        '<a href="#front">Pareto front and breakdowns</a></nav>',
        "<main>",
        _summary(result),
        '<section id="interactive"><h2>Interactive front</h2>'
        '<p class="note">Every pair of objectives. Hover a point for its design variables and objectives; drag to '
        "zoom, double-click to reset.</p>" + interactive + "</section>",
        _plots_section(result, files),
        decision_section(result, files),
        selected_section(result, files, checks or {}),
        _replay_section(result, replay),
        front_section(result, band),
        incidents_html(result.out),
        "</main>",
        "<footer>" + esc(f"cedo {cedo_version} \u00b7 plotly {plotly.__version__} \u00b7 written {when}") + "</footer>",
        "</body></html>",
    ]
    return "\n".join(page)


def write_report(result: StudyResult, path: str | Path | None = None, *, plots: Sequence[Path] | None = None,
                 pairs: Sequence[tuple[str, str]] | None = None) -> Path:
    """Write the self-contained report of a result; return its path.

    Parameters
    ----------
    result : moo.search.results.StudyResult
    path : the HTML file; default ``result.out / "report.html"``
    plots : the PNG files of ``moo.report.plots.make_plots`` if already made; by default they are made
        into ``plots/`` beside the report
    pairs : objective pairs for the 2-D fronts (see ``make_plots``), when the plots are made here

    The knee's replay (``moo.report.replay3d.make_replay``) is written into ``plots/`` beside the
    report, or kept from there when the result has no study code. With the study's code, each
    selected design's rounded values are evaluated again (``moo.report.display.rounded_check``),
    and the knee design with other planner seeds and 1 mm away (``moo.report.noise.noise_band``).
    """
    if path is None:
        if result.out is None:
            raise fail("path", None, "this result has no results folder: say where the report goes")
        path = Path(result.out) / REPORT
    path = Path(path)
    if path.exists() and path.is_dir():
        raise fail("path", str(path), "expected a file name (it is a directory)")
    if result.out is not None:
        check_folder(result.out)                  # no link where cedo writes its own files
    check_folder(path.parent)
    if plots is None:
        plots = make_plots(result, path.parent / "plots", pairs=pairs)
    replay = make_replay(result, path.parent / "plots")
    checks, band = {}, None
    if isinstance(result.study, Study):
        study, selected = result.study, list(labels_by_design(select_designs(result)))
        knee = select_designs(result).get("knee")
        # every re-evaluation in one batch on the workers; the checks and the band then read it
        objectives_again(study, [rounded_job(study, result, i) for i in selected]
                         + (band_jobs(study, result, knee) if knee is not None else []))
        checks = {i: rounded_check(study, result, i) for i in selected}
        band = noise_band(study, result, knee) if knee is not None else None
    write_file(path.parent, path.name, render_html(result, plots, replay, checks, band))
    return path


def report_from_folder(out: str | Path, study: Study | None = None, *, path: str | Path | None = None,
                       plots: Sequence[Path] | None = None, pairs: Sequence[tuple[str, str]] | None = None) -> Path:
    """Rebuild a run's result from its folder (``moo.search.results.result_from_archive``) and write its
    report, by default ``out/report.html``; ``plots`` and ``pairs`` as for :func:`write_report`.

    With no ``study`` the report comes from the archive alone (nothing is imported) and the
    design pictures already in the plots folder are embedded; with the study, the selected
    designs are re-planned and drawn again (by default the plots are made again)."""

    out = Path(out)
    if not out.is_dir():
        raise fail("results folder", str(out), "no such folder")
    return write_report(result_from_archive(study, out), path, plots=plots, pairs=pairs)
