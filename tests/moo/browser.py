"""Headless Chromium for the viewer's tests: the page's DOM and a screenshot of it."""

import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
# [s] per Chromium call: a render takes 5-40 s on a 2-core machine, more under load (the page's
# three.js loop draws every frame of the virtual-time budget in software: a screenshot of the
# design page ran past 120 s three times in one CI run), and now and then a headless call never
# returns (seen twice in 300 s timeouts); such a call is killed with its children and made
# again, with a fresh profile, up to TRIES times
TIMEOUT = 180
TRIES = 3


needs_chromium = pytest.mark.skipif(not CHROMIUM.exists(),
                                    reason="headless Chromium (/usr/bin/chromium) is not installed")


def run_chromium(args: list, *, cwd: Path | None = None, text: bool = True) -> subprocess.CompletedProcess:
    """Run headless Chromium with ``args`` (the binary first), its output captured: in its own
    process group, so a call past TIMEOUT is killed with its renderer and GPU processes (which
    would otherwise hold the pipes open), and made again, up to TRIES times."""
    for attempt in range(TRIES):
        # a killed Chromium may leave its profile locked: each try gets a profile of its own
        argv = [f"{a}-{attempt}" if attempt and str(a).startswith("--user-data-dir=") else str(a) for a in args]
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, cwd=cwd, text=text, start_new_session=True)
        try:
            out, err = proc.communicate(timeout=TIMEOUT)
            return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    raise AssertionError(f"headless Chromium did not return within {TIMEOUT} s, {TRIES} times: {args[1:]}")


def render(url: str, tmp_path: Path, attempts: int = 1, budget_ms: int = 15000,
           dom_has: tuple[str, ...] = ()) -> tuple[str, np.ndarray]:
    """(the DOM after the page ran, the screenshot's RGB pixels) of ``url`` in headless Chromium
    (software WebGL, ``budget_ms`` of virtual time, 1000 x 700; each virtual second is rendered in
    software, so a smaller budget is quicker on a busy machine). A screenshot of one colour is taken
    again, up to ``attempts`` times: on a loaded machine Chromium now and then shoots the page
    before its script has drawn anything (seen as a white page whose DOM run was complete). So is
    a DOM missing one of the texts ``dom_has``: the panel arrives over the websocket in real
    time, and on a loaded machine the virtual-time budget can run out before it does (seen once
    in a CI run beside other test processes)."""
    from PIL import Image

    def flags(budget: int) -> list[str]:
        return ["--headless=new", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                f"--virtual-time-budget={budget}", "--window-size=1000,700", f"--user-data-dir={tmp_path / 'profile'}"]

    for attempt in range(attempts):
        # a retry doubles the budget and first waits in real time: what was missing arrives over
        # the websocket in real time, which the virtual-time budget does not wait for (all three
        # attempts at one budget missed the operator panel in one CI run)
        if attempt:
            time.sleep(2.0 * attempt)
        dom = run_chromium([CHROMIUM, *flags(budget_ms * min(2, 1 + attempt)), "--dump-dom", url])
        if all(text in dom.stdout for text in dom_has):
            break
    shot = tmp_path / "page.png"
    for _ in range(attempts):
        run_chromium([CHROMIUM, *flags(budget_ms), f"--screenshot={shot}", url], cwd=tmp_path, text=False)
        pixels = np.asarray(Image.open(shot).convert("RGB"))
        if len(np.unique(pixels.reshape(-1, 3)[::97], axis=0)) > 1:
            break
    return dom.stdout + dom.stderr[-2000:], pixels


def assert_renders_in_chromium(url: str, folder: Path, budget_ms: int = 15000) -> None:
    """The page at ``url`` renders in headless Chromium: a three.js canvas in its DOM, and a
    screenshot that is not blank (``folder`` holds the browser's profile and the screenshot)."""
    dom, pixels = render(url, folder, attempts=3, budget_ms=budget_ms, dom_has=('data-engine="three.js',))
    assert re.search(r'<canvas [^>]*data-engine="three\.js', dom), dom[-2000:]
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50        # a rendered scene and panel, not blank


class WireClient:
    """A client of a viser server over its real websocket, sending the messages a browser sends
    when a person clicks a button, sets an input or drags a transform gizmo; what the server
    sends back is read and dropped."""

    def __init__(self, server):
        import viser
        from websockets.sync.client import connect

        before = len(server.get_clients())
        token = getattr(server, "cedo_token", None)           # cedo's servers want the session's token
        self.ws = connect(f"ws://127.0.0.1:{server.get_port()}/" + (f"?cedo_token={token}" if token else ""),
                          subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()
        # viser counts a client as connected (and runs its GUI callbacks) from its first camera message
        from viser._messages import ViewerCameraMessage

        self.send(ViewerCameraMessage((1.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 1.0, 0.01, 100.0, 700, 1000,
                                      (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
        until(lambda: len(server.get_clients()) > before)

    def _drain(self):
        try:
            while True:
                self.ws.recv()
        except Exception:      # the connection closed
            pass

    def send(self, message) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def set(self, handle, value) -> None:
        """What the browser sends when an input changes (a button: value True)."""
        from viser._messages import GuiUpdateMessage

        self.send(GuiUpdateMessage(handle._impl.uuid, {"value": value}))

    def click(self, button) -> None:
        self.set(button, True)

    def drag(self, gizmo, position) -> None:
        """Grab a transform gizmo, move it to ``position`` and let go."""
        from viser import _messages as m

        name = gizmo._impl.name
        self.send(m.TransformControlsDragStartMessage(name))
        self.send(m.TransformControlsUpdateMessage(name, (1.0, 0.0, 0.0, 0.0), tuple(float(p) for p in position)))
        self.send(m.TransformControlsDragEndMessage(name))

    def close(self) -> None:
        self.ws.close()


def until(condition, timeout: float = 30.0):
    """Poll ``condition()`` until it is truthy (returned) or ``timeout`` seconds pass (AssertionError)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError("timed out waiting for the browser's message to take effect")
