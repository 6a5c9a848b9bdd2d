"""The report's "Decision aids" section (``moo.report.decision`` and ``moo.report.drivers`` on the page):
which objectives conflict, what the front designs everyone reaches span, and how each
variable drives each objective."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..search.results import StudyResult
from .decision import conflict_sentence, constant_sentences, objective_correlations, rho_text, span_lines
from .drivers import DRIVER
from .page import esc, img, table


def _rho_cell(rho: float) -> str:
    cls = "" if not np.isfinite(rho) else ("bad" if rho <= -0.5 else "warn" if rho < 0 else "good")
    return f'<td class="num {cls}">{esc(rho_text(rho))}</td>'


def decision_section(result: StudyResult, files: Mapping[str, Path]) -> str:
    """The section as HTML; ``files`` maps the plots' file names to their paths."""
    corr = objective_correlations(result)
    rows = [[esc(f"{a} \u2013 {b}"), _rho_cell(over_all), _rho_cell(over_front)]
            for a, b, over_all, over_front in corr.pairs()]
    lines = span_lines(result)
    parts = ['<section id="decision"><h2>Decision aids</h2>',
             "<h3>Which objectives conflict</h3>",
             f"<p>{esc(conflict_sentence(corr))}</p>",
             "".join(f"<p>{esc(line)}</p>" for line in constant_sentences(result)),
             '<p class="note">Spearman rank correlations, stated as <b>better with better</b>: each objective '
             "is counted larger-is-better (RULA and fatigue, which are minimised, are negated) before ranking, so "
             "+1 means two objectives improve together and \u22121 that every gain on one is a loss on the other, "
             "whatever their senses. Over the evaluated designs (failed ones left out) the correlation says how "
             "the design space trades; over the front, designs no other beats, a pair that must be traded shows "
             "negative. \u2014: undefined (fewer than three designs, or an objective constant over them).</p>",
             table(["objectives", f"\u03c1 over {corr.n_archive} evaluated designs",
                    f"\u03c1 over {corr.n_front} front designs"], rows) if rows else "",
             "<h3>What works for everyone</h3>",
             f"<p>{esc(lines[0])}</p>"]
    if len(lines) > 1:
        parts.append('<ul class="why">' + "".join(f"<li>{esc(line)}</li>" for line in lines[1:]) + "</ul>"
                     '<p class="note">The span of each variable over the front designs where every (person, task) '
                     "case reached, in the variable's unit: the values those designs take, not a recommendation and "
                     "not a promise that every value in between works (the other variables change with it from design "
                     "to design).</p>")
    drivers = [DRIVER.format(name=name) for name in result.study.space.names]
    shown = [name for name in drivers if name in files]
    if shown:
        parts.append("<h3>How each variable drives each objective</h3>"
                     '<p class="note">One plot per design variable, one panel per objective: evaluated designs grey, '
                     "the front red, the front designs everyone reaches ringed green and their span shaded. Each "
                     "panel's \u03c1 is the rank correlation between the variable and the objective, better with "
                     "better: positive when a larger value goes with a better objective.</p>")
        parts += [f"<figure>{img(files[name], name)}<figcaption>{esc(name)}</figcaption></figure>" for name in shown]
    parts.append("</section>")
    return "".join(parts)
