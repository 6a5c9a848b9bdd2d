"""The report's section on failed designs and run events (``moo.search.faults`` reads them)."""

from __future__ import annotations

from pathlib import Path

from ..search.faults import describe_design, incident_lines, read_incidents
from ..text import html_text


def incidents_html(out: Path | None) -> str:
    """The report's section on failed designs and run events; "" when there were none."""
    if out is None:
        return ""
    events, failures = read_incidents(out)
    lines = incident_lines(events, failures)
    if not lines:
        return ""
    esc = html_text
    parts = ['<section id="incidents"><h2>Failed designs and run events</h2>',
             "<ul>" + "".join(f"<li>{esc(line)}</li>" for line in lines) + "</ul>"]
    if failures:
        names = list(failures[0]["design"])
        head = "".join(f"<th>{esc(n)}</th>" for n in ["generation", *names, "message"])
        rows = []
        for f in failures:
            cells = [esc(f["generation"])] + [esc(describe_design({n: f["design"].get(n)}).split("=", 1)[1])
                                              for n in names] + [esc(f["message"])]
            rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        parts.append('<p class="note">These designs raised in the study\'s code; NSGA-II counted them as '
                     "infeasible. <code>cedo run --debug</code> prints the first one's traceback; "
                     "<code>cedo resume --retry-failed</code> evaluates them again.</p>")
        parts.append(f'<table class="failures"><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>')
    if events:
        rows = "".join(f"<tr><td>{esc(e['generation'])}</td><td>{esc(e['kind'])}</td><td>{esc(e['detail'])}</td>"
                       f"<td>{esc(e['n_designs'])}</td></tr>" for e in events)
        parts.append("<table><thead><tr><th>generation</th><th>event</th><th>detail</th>"
                     f"<th>designs re-evaluated</th></tr></thead><tbody>{rows}</tbody></table>")
    parts.append("</section>")
    return "".join(parts)
