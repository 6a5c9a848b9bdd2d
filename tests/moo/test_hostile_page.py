"""Issue 26, item 2, in a real browser: the markup a received archive plants in its failures,
events and replay legend is shown as text in ``report.html`` and never runs, and a legend
colour that is a CSS ``url(...)`` never makes the page fetch anything.

The string checks of ``tests/moo/test_hostile.py`` and ``test_received.py`` say the markup is
escaped in the file; these load the page in headless Chromium and look at the DOM after its
scripts ran: the title the payload would set, the element it would create, and a listener on
127.0.0.1 that a CSS ``url()`` would reach. A control page carrying the same payload raw shows
that this browser, with these flags, does run it and does fetch it, so a pass is not the
harness failing to notice.
"""

import json
import re
import shutil
import socket
import sqlite3
import threading
from pathlib import Path

import pytest

from moo.cli import main
from moo.search.archive import ARCHIVE
from tests.moo.browser import CHROMIUM, run_chromium
from tests.moo.trust_files import one_line_error, study_file

PAYLOAD = "<img src=x onerror=\"document.title='pwned'\">"
TITLE = re.compile(r"<title>(.*?)</title>", re.S)
PLANTED_IMG = re.compile(r"<img\b[^>]*\bonerror", re.I)       # the payload parsed as an element
SHOWN = "&lt;img src=x onerror=\"document.title='pwned'\"&gt;"  # the payload as text, as the DOM dumps it

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="headless Chromium (/usr/bin/chromium) is not "
                                "installed (apt-get install chromium); CI installs it in .ci/run")


class Listener:
    """A TCP listener on 127.0.0.1 counting the connections made to it (and closing them)."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.hits = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self):
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:          # the timeout: look at the stop flag again
                continue
            self.hits += 1
            conn.close()

    def close(self):
        self._stop.set()
        self._thread.join()
        self.sock.close()


@pytest.fixture
def listener():
    got = Listener()
    yield got
    got.close()


def _dom(url: str, profile: Path) -> str:
    """The DOM of ``url`` after its scripts ran (software WebGL, so the replay draws its legend)."""
    done = run_chromium([CHROMIUM, "--headless=new", "--no-sandbox", "--use-gl=swiftshader",
                         "--enable-unsafe-swiftshader", "--no-first-run", "--disable-background-networking",
                         "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                         f"--user-data-dir={profile}", "--virtual-time-budget=10000", "--dump-dom", url])
    assert done.returncode == 0 and "<body" in done.stdout, done.stderr[-2000:]
    return done.stdout


@pytest.fixture(scope="module")
def received(tmp_path_factory):
    """The results folder of a user's quick run, as a colleague would send it (made once)."""
    root = tmp_path_factory.mktemp("page")
    out = root / "run"
    assert main(["run", str(study_file(root)), "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    (out / ".cedo.lock").unlink(missing_ok=True)
    return out


def _copy(received: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "received"
    shutil.copytree(received, folder, symlinks=True)
    return folder


def _replay_path(folder: Path) -> Path:
    return folder / "plots" / "replay_knee.json"


def test_the_control_page_runs_the_payload_and_fetches_the_url(tmp_path, listener):
    """The detectors work: the same payload and CSS url, pasted raw, run and fetch here."""
    page = tmp_path / "control.html"
    page.write_text(f"<!doctype html><html><head><title>cedo report</title></head><body><p>{PAYLOAD}</p>"
                    f'<div style="width:9px;height:9px;background:url(http://127.0.0.1:{listener.port}/x)"></div>'
                    "</body></html>")
    dom = _dom(page.as_uri(), tmp_path / "profile")
    assert TITLE.search(dom).group(1) == "pwned" and PLANTED_IMG.search(dom), dom[:2000]
    assert listener.hits >= 1


def test_markup_planted_in_failures_events_and_the_legend_is_text_in_chromium(received, tmp_path, listener):
    folder = _copy(received, tmp_path)
    with sqlite3.connect(folder / ARCHIVE) as db:
        db.execute("INSERT INTO failures VALUES ('k', 1, '[0.1]', ?, ?, 'tb', 0.5, 1.0)",
                   (json.dumps({"triangle_x": PAYLOAD}), PAYLOAD))
        db.execute("INSERT INTO events (created, generation, kind, detail, n_designs) VALUES (1.0, 1, ?, ?, 1)",
                   (PAYLOAD, PAYLOAD))
    db.close()
    replay = json.loads(_replay_path(folder).read_text())
    replay["legend"][0][1] = PAYLOAD
    _replay_path(folder).write_text(json.dumps(replay))

    assert main(["report", str(folder)]) == 0
    dom = _dom((folder / "report.html").resolve().as_uri(), tmp_path / "profile")

    assert "pwned" not in TITLE.search(dom).group(1), TITLE.search(dom).group(0)   # the onerror never ran
    assert not PLANTED_IMG.search(dom), PLANTED_IMG.search(dom)                     # no element was made
    body = re.search(r"<body\b[^>]*>", dom).group(0)
    assert 'data-cedo-loaded="1"' in body and 'data-cedo-errors="0"' in body, body
    # shown as text: in the incidents tables (the failure's message and design, the event's kind
    # and detail) and in the replay's legend, which the page's script builds with text nodes
    assert dom.count(SHOWN) >= 5, dom.count(SHOWN)
    legend = re.search(r'<div class="cedo-replay-legend[^"]*">(.*?)</div>', dom, re.S)
    assert legend and SHOWN in legend.group(1), legend
    assert listener.hits == 0


def test_a_legend_colour_that_is_a_url_is_refused_and_never_fetched(received, tmp_path, listener, capsys):
    """`cedo report` refuses the replay (the colour is parsed, not pasted: one line, exit 2) and
    leaves the page it had; and should a page carry such a colour anyway (the replay data edited
    in the HTML), its script draws no colour that is not #rrggbb, so nothing is fetched."""
    folder = _copy(received, tmp_path)
    before = (folder / "report.html").read_bytes()
    url = f"url(http://127.0.0.1:{listener.port}/x)"
    replay = json.loads(_replay_path(folder).read_text())
    replay["legend"][0][0] = url
    _replay_path(folder).write_text(json.dumps(replay))

    assert main(["report", str(folder)]) == 2
    one_line_error(capsys.readouterr().err, "legend")
    assert (folder / "report.html").read_bytes() == before

    page = before.decode("utf-8")
    data = re.compile(r'(<script type="application/json" class="cedo-replay-data">)(.*?)(</script>)', re.S)
    embedded = json.loads(data.search(page).group(2))
    embedded["legend"][0][0] = url
    text = json.dumps(embedded).replace("</", "<\\/")
    edited = tmp_path / "edited.html"
    edited.write_text(data.sub(lambda m: m.group(1) + text + m.group(3), page, count=1), encoding="utf-8")
    dom = _dom(edited.as_uri(), tmp_path / "profile")
    legend = re.search(r'<div class="cedo-replay-legend[^"]*">(.*?)</div>', dom, re.S)
    assert legend and embedded["legend"][0][1] in legend.group(1), "the replay drew no legend"
    assert "url(" not in legend.group(1)
    assert listener.hits == 0
