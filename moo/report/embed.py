"""What the report embeds, each once and small: its PNG plots in 256 colours when that is
smaller, and the interactive front (plotly.js inline) with each design's hover text stored once
however many pairs of objectives show the design."""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from kinematics.errors import InputError

from ..folder import check_entry
from ..text import terminal_text

if TYPE_CHECKING:
    import plotly.graph_objects as go


def page_png(path: str | Path) -> bytes:
    """A PNG as the page embeds it: an opaque picture in 256 colours when that is smaller (a
    plot has few colours; the file in ``plots/`` keeps all of them), else the file as it is."""
    from PIL import Image

    check_entry(Path(path))
    data = Path(path).read_bytes()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
                if image.format != "PNG":
                    raise ValueError(f"a {image.format} picture")
                if image.mode not in ("RGB", "RGBA") or (image.mode == "RGBA" and image.getextrema()[3][0] < 255):
                    image.verify()
                    return data
                small = io.BytesIO()
                image.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(small, "PNG", optimize=True)
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombWarning, Image.DecompressionBombError) as exc:
        raise InputError(f"picture={terminal_text(repr(str(path)))}: is not a PNG cedo can embed "
                         f"({terminal_text(type(exc).__name__)}); delete it, or redraw it with 'cedo report --study'") \
            from None
    return small.getvalue() if small.tell() < len(data) else data


def _script_json(value: object) -> str:
    """JSON that cannot end the script element it is written in."""
    return json.dumps(value, separators=(",", ":")).replace("<", "\\u003c").replace(">", "\\u003e")


def shared_hover(fig: go.Figure) -> tuple[dict, list[str]]:
    """The figure as plotly JSON with each trace's hover text replaced by ``customdata``, indices
    into one list of distinct texts: a design shown in every pair of objectives carries its text
    once, not once per pair."""
    figure = json.loads(fig.to_json())
    index: dict[str, int] = {}
    for trace in figure["data"]:
        if isinstance(trace.get("text"), list):
            trace["customdata"] = [index.setdefault(t, len(index)) for t in trace.pop("text")]
    return figure, list(index)


def front_html(fig: go.Figure, filename: str) -> str:
    """The interactive front as a page fragment: plotly.js inline, the figure, and a few lines
    that give each trace its hover texts back from :func:`shared_hover`'s list."""
    import plotly.offline

    figure, texts = shared_hover(fig)
    config = {"displaylogo": False, "responsive": True, "toImageButtonOptions": {"filename": filename}}
    height = figure["layout"].get("height", 480)
    return (f'<div id="cedo-interactive-front" class="plotly-graph-div" style="height:{height}px; width:100%;"></div>'
            "<script>window.PlotlyConfig = {MathJaxConfig: 'local'};</script>"
            f"<script>{plotly.offline.get_plotlyjs()}</script>"
            "<script>(function () {\n"
            f"  var texts = {_script_json(texts)}, figure = {_script_json(figure)}, config = {_script_json(config)};\n"
            "  figure.data.forEach(function (t) {\n"
            "    if (t.customdata) { t.text = t.customdata.map(function (k) { return texts[k]; }); }\n"
            "  });\n"
            '  Plotly.newPlot("cedo-interactive-front", figure.data, figure.layout, config);\n'
            "})();</script>")
