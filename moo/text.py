"""Strings from a results folder are data: one escaping helper per place they go.

A received folder's archive, ``study.json`` and replay file may hold any text, and SQLite stores
text even in an INTEGER column. Whatever reaches a page, a stylesheet, viser's markdown or the
terminal goes through the helper of that context:

* :func:`html_text` for HTML text and attribute values (quotes escaped too);
* :func:`css_colour` for a colour: parsed (``#rgb``, ``#rrggbb``, ``rgb(r, g, b)``) and written
  back as ``#rrggbb``; anything else is an ``InputError``, never pasted into CSS;
* :func:`markdown_text` for viser's markdown: HTML and markdown's own syntax escaped, one line,
  so a cell is shown as the text it is and never rendered as markup;
* :func:`terminal_text` for the terminal: control characters (escape sequences, carriage
  returns, ...) shown as ``\\xNN`` instead of being obeyed.
"""

from __future__ import annotations

import html
import re
import unicodedata

from kinematics.errors import InputError

__all__ = ["css_colour", "html_text", "markdown_text", "terminal_text"]


def html_text(value: object) -> str:
    """HTML-escaped text of any value, safe in element text and in a quoted attribute."""
    return html.escape(str(value), quote=True)


_HEX = re.compile(r"#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})")
_RGB = re.compile(r"rgb\(\s*(\d{1,3})\s*,\s*(\d{1,3})\s*,\s*(\d{1,3})\s*\)")


def css_colour(value: object, what: str = "colour") -> str:
    """``value`` parsed as a colour and written as ``#rrggbb``; an InputError for anything else."""
    if isinstance(value, str) and len(value) <= 40:
        found = _HEX.fullmatch(value.strip())
        if found:
            digits = found.group(1)
            if len(digits) == 3:
                digits = "".join(c * 2 for c in digits)
            return "#" + digits.lower()
        found = _RGB.fullmatch(value.strip())
        if found and all(int(c) <= 255 for c in found.groups()):
            return "#" + "".join(f"{int(c):02x}" for c in found.groups())
    shown = terminal_text(repr(value) if not isinstance(value, str) else repr(value[:40]))
    raise InputError(f"{what}={shown}: expected a colour #rgb, #rrggbb or rgb(r, g, b)")


# Markdown's own syntax, and what HTML needs escaped; a backslash makes a markdown character literal.
_MARKDOWN = re.compile(r"([\\`*_{}\[\]#!|~])")


def markdown_text(value: object) -> str:
    """Text for viser's markdown (a table cell, a line): HTML escaped as entities, markdown's
    characters escaped with a backslash, line breaks and control characters as spaces."""
    text = "".join(" " if unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp") else c for c in str(value))
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    return _MARKDOWN.sub(r"\\\1", text)


def terminal_text(value: object) -> str:
    """Text safe to print: every control character (ESC, CR, BEL, C1 codes, bidi overrides...)
    shown as an escape (``\\x1b``) rather than sent to the terminal; newlines and tabs kept."""
    out = []
    for c in str(value):
        if c in "\n\t" or unicodedata.category(c) not in ("Cc", "Cf"):
            out.append(c)
        else:
            code = ord(c)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
    return "".join(out)
