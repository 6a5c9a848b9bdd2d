"""The report's design sections: the selected designs (the knee and the extremes) with their
pictures, and every front design with its breakdown.

A design is named by its number, the archive's id ("design #108"), as in ``cedo view``,
``front.csv`` and the command line. Its values are shown rounded to what a designer can build
(``moo.report.display``), beside the rounded design evaluated again (``RoundedCheck``, when the
report was made with the study's code) or a note that it was not; a value on a bound of its
variable is flagged. Every value from a results folder is HTML-escaped (``esc``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..search.results import StudyResult, accommodation
from ..study import Study
from .breakdown import breakdown_html
from .decision import (
    conflict_sentence,
    constant_sentences,
    ideal_distance,
    labels_by_design,
    objective_correlations,
    select_designs,
)
from .display import (
    RoundedCheck,
    bound_lines,
    bound_marks,
    design_text,
    objective_text,
    objectives_text,
    value_text,
)
from .noise import NoiseBand
from .page import esc, img, table
from .style import design_label, objective_label, sense, variable_label

DAGGER = " \u2020"      # a value on a bound of its variable


def tags(labels: Sequence[str]) -> str:
    """The "knee point" / "best rula" tags of a design, as HTML."""
    return "".join(f'<span class="tag{" knee" if n == "knee" else ""}">{esc(design_label(n))}</span>' for n in labels)


def _bounds_note(result: StudyResult) -> str:
    lines = bound_lines(result)
    if not lines:
        return ""
    return ('<p class="warning">Front designs on a bound of the design space (marked \u2020 below):</p><ul class="why">'
            + "".join(f"<li>{esc(line)}</li>" for line in lines) + "</ul>")


def _marked_design(result: StudyResult, index: int) -> str:
    """A design's rounded values, one line, a value on a bound marked \u2020."""
    marks = bound_marks(result, index)
    return ", ".join(f"{v.name} = {value_text(v, result.designs[index][v.name])}"
                     + (f" \u2020 ({marks[v.name]} bound)" if v.name in marks else "")
                     for v in result.study.space.variables)


def _check_text(result: StudyResult, index: int, checks: Mapping[int, RoundedCheck]) -> str:
    if index in checks:
        return checks[index].text
    if not isinstance(result.study, Study):
        return ("the rounded values were not evaluated again (that needs the study's code: cedo report --study "
                "FILE_OR_NAME); front.csv holds the full-precision values, which reproduce the scores")
    return "the rounded values were not evaluated again; front.csv holds the full-precision values"


def selected_section(result: StudyResult, files: Mapping, checks: Mapping[int, RoundedCheck]) -> str:
    """The knee and the extremes: their rounded values, the rounded design evaluated again
    (``checks``, by row of X), their pictures."""
    groups = labels_by_design(select_designs(result))
    parts = ['<section id="selected"><h2>Selected designs</h2>',
             '<p class="note">The <b>knee point</b> is, among the front designs with the front\'s best accessibility, '
             "the one nearest the ideal point: each objective is scaled over the front so that the best front value "
             "is 0 and the worst is 1 (an objective constant over the front counts 0), and the knee has the smallest "
             "Euclidean norm of that vector; it never trades reach for posture. The <b>extremes</b> "
             "are the front designs best on each objective (ties broken by the distance to the ideal point). Values "
             "are rounded to what a designer can build (a millimetre, a tenth of a degree); each design's rounded "
             "values are evaluated again beside it. Each picture is the design re-planned with the study seed: one "
             "person per panel, seen in 3-D and from the side.</p>", _bounds_note(result)]
    d = dict(zip((int(i) for i in result.front), ideal_distance(result), strict=True))
    for index, labels in groups.items():
        number = result.number(index)
        objectives = ", ".join(f"{o} ({sense(o)}) = {objective_text(f)}"
                               for o, f in zip(result.study.objectives, result.F[index], strict=True))
        parts.append(f'<h3>Design #{number} {tags(labels)}</h3>'
                     f"<p>{esc(_marked_design(result, index))}<br>{esc(objectives)}<br>"
                     f"{esc(_check_text(result, index, checks))}<br>"
                     f'<span class="note">distance to the ideal point {d.get(index, float("nan")):.3f}; '
                     f'<a href="#design-{number}">breakdown per (mannequin, task)</a></span></p>')
        picture = files.get(f"design_{labels[0]}.png")
        if picture is not None:
            parts.append(f"<figure>{img(picture, f'design {number}')}</figure>")
        elif not isinstance(result.study, Study):
            parts.append('<p class="note">No picture of this design in the results folder: drawing it re-plans '
                         "the design, which needs the study's code (cedo report --study FILE_OR_NAME).</p>")
    parts.append("</section>")
    return "".join(parts)


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def front_section(result: StudyResult, band: NoiseBand | None = None) -> str:
    """Every front design by number: rounded values (\u2020 on a bound), objectives, reach, people
    accommodated, and its breakdown; the knee's noise band (``moo.report.noise``), if given."""
    study = result.study
    groups = labels_by_design(select_designs(result))
    front = sorted(int(i) for i in result.front)
    header = ["design", "selected as"] + [esc(variable_label(v)) for v in study.space.variables] \
        + [esc(objective_label(study, o, unit=False)) for o in study.objectives] + ["reached", "accommodated", ""]
    rows, classes = [], []
    fitted, people = accommodation(result), len(study.members)
    for i in front:
        number, marks = result.number(i), bound_marks(result, i)
        cases = result.breakdowns[i] if i < len(result.breakdowns) else []
        reached = f"{sum(bool(c.get('reached')) for c in cases)} / {len(cases)}" if cases else "\u2014"
        share = f"{fitted[i] * people:.0f} / {people}" if np.isfinite(fitted[i]) else "\u2014"
        rows.append([f"#{number}", tags(groups.get(i, []))]
                    + [f'<td class="num">{esc(value_text(v, result.designs[i][v.name], unit=False))}'
                       f'{DAGGER if v.name in marks else ""}</td>' for v in study.space.variables]
                    + [f'<td class="num">{esc(objective_text(f))}</td>' for f in result.F[i]]
                    + [f'<td class="num">{esc(reached)}</td>', f'<td class="num">{esc(share)}</td>',
                       f'<a href="#design-{number}">breakdown</a>'])
        classes.append("selected" if i in groups else "")
    parts = ['<section id="front"><h2>The Pareto front</h2>',
             f'<p class="note">{len(front)} designs that no other evaluated design beats on every objective, '
             "by design number (the archive's id, as in the plots, cedo view, front.csv and the command line). "
             "Values rounded to what a designer can build (front.csv keeps them at full precision); \u2020: on a "
             "bound of the design space. Objectives in their natural sense; reached: the (person, task) cases that "
             "reached; accommodated: the people all of whose tasks reached.</p>",
             table(header, rows, row_classes=classes),
             f'<p class="noise">{esc(_capital(band.text()))}.</p>' if band is not None else "",
             "<h3>Breakdown per (mannequin, task)</h3>"
             '<p class="note">Reach: whether the plan reached the target and, if not, why (and whether the target was '
             "within the reach envelope at all). RULA: the grand score of the final (held) posture, its action level "
             "and the body part to change first. Fatigue: the fatigue index after the motion and the hold, and the "
             "joint that fatigued most. Target seen: in the final posture. Interventions: the agents that acted when "
             "the planner was stuck, and how often they helped.</p>"]
    open_all = len(front) <= 6
    for i in front:
        number = result.number(i)
        is_open = " open" if (open_all or i in groups) else ""
        parts.append(f'<details id="design-{number}"{is_open}><summary>Design #{number} {tags(groups.get(i, []))}'
                     f'<span class="note"> {esc(design_text(study.space, result.designs[i]))} \u2014 '
                     f'{esc(objectives_text(study.objectives, result.F[i]))}</span></summary>'
                     + breakdown_html(result.breakdowns[i] if i < len(result.breakdowns) else []) + "</details>")
    parts.append("</section>")
    return "".join(parts)


# --------------------------------------------------------------------------- the command line
def knee_lines(result: StudyResult, check: RoundedCheck | None, band: NoiseBand | None = None) -> list[str]:
    """What the command line says of the front after its spans: the most conflicting objectives
    and those constant on the front (``moo.report.decision``), the knee design (its number, its
    rounded values, a value on a bound marked, its objectives, the rounded design evaluated
    again: ``check``, or that it was not; its noise band: ``band``), and the front's values on a
    bound (:func:`bound_lines`)."""
    knee = select_designs(result).get("knee")
    if knee is None:
        return []
    head = [f"objectives: {conflict_sentence(objective_correlations(result))}"]
    head += [f"objectives: {line}" for line in constant_sentences(result)]
    marks = bound_marks(result, knee)
    values = ", ".join(f"{v.name} = {value_text(v, result.designs[knee][v.name])}"
                       + (f" (on its {marks[v.name]} bound)" if v.name in marks else "")
                       for v in result.study.space.variables)
    lines = head + [f"knee design #{result.number(knee)}: {values}",
             f"  {objectives_text(result.study.objectives, result.F[knee])}",
             f"  {check.text if check is not None else 'the rounded values were not evaluated again'}"]
    if band is not None:
        lines.append(f"  {band.text()}")
    return lines + [f"bound: {line}" for line in bound_lines(result)]
