"""The HTML pieces of the report's page: escaped text, tables of escaped cells, and PNG
pictures embedded as data URIs (:func:`moo.report.embed.page_png`), shared by :mod:`moo.report` and
the sections it draws from other modules (:mod:`moo.report.decision_page`)."""

from __future__ import annotations

import base64
from collections.abc import Sequence
from pathlib import Path

from ..text import html_text
from .embed import page_png


def esc(value: object) -> str:
    """HTML-escaped text of any value (``moo.text.html_text``: the one helper for HTML)."""
    return html_text(value)


def img(path: Path, alt: str) -> str:
    """An ``<img>`` holding a PNG file as a data URI."""
    data = base64.b64encode(page_png(path)).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{esc(alt)}">'


def table(header: Sequence[str], rows: Sequence[Sequence[str]], *, cls: str = "",
          row_classes: Sequence[str] | None = None) -> str:
    """A table from already-escaped cells."""
    out = [f'<div class="scroll"><table class="{cls}"><thead><tr>'
           + "".join(f"<th>{h}</th>" for h in header) + "</tr></thead><tbody>"]
    for k, row in enumerate(rows):
        rc = row_classes[k] if row_classes else ""
        out.append(f'<tr class="{rc}">' + "".join(c if c.startswith("<td") else f"<td>{c}</td>" for c in row) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)
