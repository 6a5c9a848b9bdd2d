"""Headless Chromium for the viewer's tests: the page's DOM and a screenshot of it."""

import subprocess
from pathlib import Path

import numpy as np

CHROMIUM = Path("/usr/bin/chromium")


def render(url: str, tmp_path: Path) -> tuple[str, np.ndarray]:
    """(the DOM after the page ran, the screenshot's RGB pixels) of ``url`` in headless Chromium
    (software WebGL, 15 s of virtual time, 1000 x 700)."""
    from PIL import Image

    flags = ["--headless=new", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
             "--virtual-time-budget=15000", "--window-size=1000,700", f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run([str(CHROMIUM), *flags, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    shot = tmp_path / "page.png"
    subprocess.run([str(CHROMIUM), *flags, f"--screenshot={shot}", url], capture_output=True, timeout=120,
                   cwd=tmp_path)
    return dom.stdout + dom.stderr[-2000:], np.asarray(Image.open(shot).convert("RGB"))
