"""The report's 3-D replay of the knee design: the payload (shapes, frame counts, transforms that
decode back to the planned poses, each array once), the report that embeds nothing twice and is
smaller for it, and the replay played in headless Chromium with the network off: a canvas that
draws, a timeline that moves the picture."""

import base64
import contextlib
import json
import re
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import trimesh

from moo.geometry import Mesh, scene_meshes, shape_mesh, shape_poses
from moo.report import interactive_front, replay3d, write_report
from moo.report.decision import select_designs
from moo.report.embed import page_png
from moo.report.outputs import run_and_report
from moo.report.replay3d import (
    MAX_FRAMES,
    REPLAY,
    bounded_mesh,
    case_poses,
    decode,
    kept_frames,
    make_replay,
    replay_html,
    replay_payload,
    unquantise,
)
from moo.search.results import result_from_archive
from moo.study import plan_design
from tests.moo.small_study import LAYOUT
from tests.moo.test_plots_report import CHROMIUM, SHELF, _distinct_colours, _need_chromium


@pytest.fixture(scope="module")
def planned():
    """A mannequin design planned once: two people reaching a part on a shelf."""
    return plan_design(SHELF, [1.0], seed=2)


@pytest.fixture(scope="module")
def shelf_run(tmp_path_factory):
    """A small run of the shelf study with its results folder, plots, replay and report."""
    out = tmp_path_factory.mktemp("shelf") / "run"
    result = run_and_report(SHELF, seed=2, pop_size=4, n_gen=1, n_jobs=1, out=out)
    return result, out / "report.html"


# --------------------------------------------------------------------------- the payload
def test_the_payload_holds_every_case_at_its_kept_frames(planned):
    scene, cases = planned
    payload = replay_payload(scene, cases)
    json.dumps(payload)                                           # plain JSON
    assert payload["format"] == "cedo-replay/1"
    assert payload["people"] == ["M50", "F50"] and payload["tasks"] == ["reach"]
    assert len(payload["cases"]) == len(cases) == 2
    longest = max(len(c.result.path) for c in cases)
    assert payload["stride"] == max(1, -(-(longest - 1) // (MAX_FRAMES - 1)))
    counts = []
    for case, c in zip(cases, payload["cases"], strict=True):
        steps = decode(payload, c["steps"])
        assert np.array_equal(steps, kept_frames(len(case.result.path), payload["stride"]))
        assert steps[0] == 0 and steps[-1] == len(case.result.path) - 1 and len(steps) <= MAX_FRAMES
        S = len(case.model.body.shapes)
        assert c["positions"]["shape"] == [len(steps), S, 3] and c["rotations"]["shape"] == [len(steps), S, 4]
        assert c["trace"]["shape"] == [len(steps), 3] and c["eyes"]["shape"] == [len(steps), 3]
        assert [s["name"] for s in c["shapes"]] == [s.name for s in case.model.body.shapes]
        assert (c["label"], c["task"], c["reached"], c["n_steps"]) == \
               (case.label, case.task, case.result.reached, case.result.n_steps)
        counts.append(len(steps))
    assert payload["n_frames"] == max(counts)
    # the body parts in kinematics.draw's colours, the target and the gaze marked, the scene grey
    colours = {s["name"]: s["colour"] for s in payload["cases"][0]["shapes"]}
    assert colours["torso"] == "#4f7cac" and colours["head"] == "#c98c6b" and colours["right_thigh"] == "#3b5b7d"
    assert [m["name"] for m in payload["markers"]] == ["part"]
    assert np.allclose(payload["markers"][0]["position"], scene.targets["part"].position)
    assert [s["name"] for s in payload["scene"]] == ["shelf"] and payload["scene"][0]["colour"] == "#b0b0b0"
    assert {"torso", "upper arm", "scene (see-through)", "target: part", "line of sight"} <= \
           {text for _, text in payload["legend"]}


def test_the_payload_decodes_back_to_the_planned_transforms(planned):
    scene, cases = planned
    payload = replay_payload(scene, cases)
    box = np.asarray(payload["box"])
    step = np.max(box[1] - box[0]) / 65535
    for k, case in enumerate(cases):
        steps = decode(payload, payload["cases"][k]["steps"])
        expected = np.array([shape_poses(case.model, case.result.path[s]) for s in steps])
        got = case_poses(payload, k)
        assert got.shape == expected.shape
        assert np.abs(got[..., :3, 3] - expected[..., :3, 3]).max() <= step
        assert np.abs(got[..., :3, :3] - expected[..., :3, :3]).max() < 2e-4
        trace = unquantise(decode(payload, payload["cases"][k]["trace"]), box)
        assert np.abs(trace - case.result.effector_path[steps]).max() <= step
    # the geometries are the viewer's meshes: the shapes in their own frames, the scene in the world
    geometry = payload["geometries"]
    for c, case in zip(payload["cases"], cases, strict=True):
        for s, shape in zip(c["shapes"], case.model.body.shapes, strict=True):
            g, mesh = geometry[s["geometry"]], shape_mesh(shape)
            assert np.array_equal(decode(payload, g["faces"]), mesh.faces)
            assert np.abs(unquantise(decode(payload, g["vertices"]), g["box"]) - mesh.vertices).max() < 1e-5
    g, mesh = geometry[payload["scene"][0]["geometry"]], scene_meshes(scene)[0]
    assert np.abs(unquantise(decode(payload, g["vertices"]), g["box"]) - mesh.vertices).max() < 1e-5


def test_every_array_is_stored_once(planned):
    scene, cases = planned
    payload = replay_payload(scene, cases)
    assert len(set(payload["blobs"])) == len(payload["blobs"])
    # a person's left and right hands are one shape: one geometry; every capsule of 16 x 16 one set of faces
    shapes = {s["name"]: s["geometry"] for s in payload["cases"][0]["shapes"]}
    assert shapes["left_hand"] == shapes["right_hand"]
    faces = {json.dumps(g["faces"]) for g in payload["geometries"]}
    assert len(faces) < len(payload["geometries"])
    # two tasks that plan the same trajectory share its arrays
    twice = replay_payload(scene, [cases[0], cases[0]])
    assert [twice["cases"][0][k] == twice["cases"][1][k] for k in ("positions", "rotations", "trace")] == [True] * 3
    assert len(twice["blobs"]) < 2 * len(replay_payload(scene, [cases[0]])["blobs"])


def test_a_long_trajectory_is_decimated(planned, monkeypatch):
    scene, cases = planned
    monkeypatch.setattr(replay3d, "MAX_FRAMES", 10)
    payload = replay_payload(scene, cases)
    longest = max(len(c.result.path) for c in cases)
    assert payload["stride"] == -(-(longest - 1) // 9) > 1 and payload["n_frames"] <= 10
    for case, c in zip(cases, payload["cases"], strict=True):
        steps = decode(payload, c["steps"])
        assert steps[-1] == len(case.result.path) - 1 and np.all(np.diff(steps) <= payload["stride"])


def test_a_big_mesh_is_thinned_within_its_bounds():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.3)          # 20,480 triangles
    mesh = Mesh("ball", np.asarray(sphere.vertices), np.asarray(sphere.faces))
    small = bounded_mesh(mesh, 2000)
    assert 200 < len(small.faces) <= 2000 and small.faces.max() < len(small.vertices)
    assert np.all(small.bounds[0] >= mesh.bounds[0] - 1e-9) and np.all(small.bounds[1] <= mesh.bounds[1] + 1e-9)
    assert np.allclose(small.bounds, mesh.bounds, atol=0.05)                   # still the same ball
    assert bounded_mesh(small, 2000) is small


def test_planar_robots_each_have_their_colour():
    scene, cases = plan_design(LAYOUT, [0.0, 0.0, 0.3], seed=1)
    payload = replay_payload(scene, cases)
    colours = [{s["colour"] for s in c["shapes"]} for c in payload["cases"]]
    assert all(len(c) == 1 for c in colours) and len({next(iter(c)) for c in colours}) == len(cases)
    assert {c.label for c in cases} <= {text for _, text in payload["legend"]}


def test_the_fragment_cannot_be_closed_by_the_study_text(planned, tmp_path):
    scene, cases = planned
    payload = replay_payload(scene, cases, title="</script><script>alert(1)</script>")
    path = tmp_path / "replay.json"
    path.write_text(json.dumps(payload))
    fragment = replay_html(path)
    data = re.search(r'<script type="application/json" class="cedo-replay-data">(.*?)</script>', fragment, re.S)
    assert json.loads(data.group(1))["title"] == payload["title"]
    assert "alert(1)</script>" not in fragment and "<script>alert" not in fragment
    assert fragment.count("<canvas") == 1 and 'class="cedo-replay-frame"' in fragment


def test_without_the_study_code_the_runs_replay_is_kept(shelf_run, tmp_path):
    result, report = shelf_run
    kept = report.parent / "plots" / REPLAY
    assert kept.is_file()
    summary = result_from_archive(None, report.parent)
    assert make_replay(summary, tmp_path / "elsewhere") == kept
    kept_text = kept.read_text()
    kept.rename(kept.with_suffix(".away"))
    try:
        assert make_replay(summary, tmp_path / "elsewhere") is None
        page = write_report(summary, tmp_path / "no_replay.html", plots=[])
        assert "No replay: the results folder holds no replay" in page.read_text()
    finally:
        kept.with_suffix(".away").rename(kept)
    assert kept.read_text() == kept_text


# --------------------------------------------------------------------------- the report
def _plotly_js() -> str:
    import plotly.offline

    return plotly.offline.get_plotlyjs()


def test_the_report_embeds_nothing_twice(shelf_run):
    result, report = shelf_run
    text = report.read_text(encoding="utf-8")
    assert text.count(_plotly_js()) == 1
    rest = text.replace(_plotly_js(), "")
    blobs = re.findall(r"[A-Za-z0-9+/]{64,}={0,2}", rest)             # every long base64 run: images, arrays
    assert len(blobs) > 10 and len(set(blobs)) == len(blobs)
    assert text.count('class="cedo-replay-canvas"') == 1 and text.count("cedo-replay/1") == 1
    # each design's hover text once, though the front shows it in every pair of objectives
    fig = interactive_front(result)
    assert len(fig.data) > 4                                         # several pairs, several groups each
    for i in result.numbers:                                         # the designs' numbers, the archive's ids
        assert rest.count(f"design #{i}\\u003c/b\\u003e") == 1, i
    # the pictures as the page embeds them: fewer colours, the same size, smaller
    picture = report.parent / "plots" / "design_knee.png"
    small = page_png(picture)
    assert len(small) < len(picture.read_bytes()) / 2
    assert base64.b64encode(small).decode() in rest


def test_the_report_is_smaller_than_it_was(shelf_run):
    """Beside plotly.js (4.8 MB), this page was 1.12 MB before the pictures were embedded in
    256 colours and the hover texts once; it is about 0.4 MB with the replay."""
    _, report = shelf_run
    text = report.read_text(encoding="utf-8")
    replay = (report.parent / "plots" / REPLAY).stat().st_size
    assert replay < 300_000
    assert len(text) - len(_plotly_js()) < 700_000


# --------------------------------------------------------------------------- in a browser
class _Page:
    """One page of a headless Chromium, driven over the DevTools protocol."""

    def __init__(self, ws) -> None:
        self.ws, self.n, self.events = ws, 0, []

    def call(self, method: str, **params) -> dict:
        self.n += 1
        self.ws.send(json.dumps({"id": self.n, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv(timeout=60))
            if message.get("id") == self.n:
                assert "error" not in message, message
                return message["result"]
            self.events.append(message)

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def wait(self, expression: str, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while not self.evaluate(expression):
            assert time.monotonic() < end, f"timed out waiting for {expression}"
            time.sleep(0.2)

    def screenshot(self, rect: list, path: Path) -> Path:
        """A region of the page (document coordinates [CSS px]) as PNG."""
        clip = dict(x=rect[0], y=rect[1], width=rect[2], height=rect[3], scale=1)
        path.write_bytes(base64.b64decode(self.call("Page.captureScreenshot", format="png", clip=clip)["data"]))
        return path


@contextlib.contextmanager
def _devtools(profile: Path):
    """Headless Chromium with software WebGL, no name resolution, on a DevTools port of its choice."""
    from websockets.sync.client import connect

    log = profile.with_suffix(".log")
    with open(log, "w") as err:
        proc = subprocess.Popen([CHROMIUM, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                                 "--enable-unsafe-swiftshader", "--no-first-run", "--disable-background-networking",
                                 "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                                 "--hide-scrollbars", "--host-resolver-rules=MAP * ~NOTFOUND",
                                 "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
                                 "--window-size=1280,900", f"--user-data-dir={profile}", "about:blank"],
                                stdout=subprocess.DEVNULL, stderr=err, stdin=subprocess.DEVNULL)
    try:
        end, found = time.monotonic() + 60, None
        while not found:
            assert time.monotonic() < end and proc.poll() is None, log.read_text()[-2000:]
            time.sleep(0.1)
            found = re.search(r"DevTools listening on ws://127\.0\.0\.1:(\d+)/", log.read_text())
        with urllib.request.urlopen(f"http://127.0.0.1:{found.group(1)}/json/list", timeout=10) as listing:
            target = next(t for t in json.load(listing) if t["type"] == "page")
        with connect(target["webSocketDebuggerUrl"], max_size=None) as ws:
            yield _Page(ws)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _changed(a: Path, b: Path) -> float:
    import matplotlib.image

    x, y = matplotlib.image.imread(a)[..., :3], matplotlib.image.imread(b)[..., :3]
    assert x.shape == y.shape
    return float(np.mean(np.any(np.abs(x - y) > 1e-3, axis=-1)))


CANVAS = "document.querySelector('.cedo-replay-canvas')"


def test_the_replay_plays_in_headless_chromium_with_the_network_off(shelf_run, tmp_path):
    _need_chromium()
    result, report = shelf_run
    with _devtools(tmp_path / "profile") as page:
        page.call("Network.enable")
        page.call("Network.emulateNetworkConditions", offline=True, latency=0, downloadThroughput=-1,
                  uploadThroughput=-1)
        page.call("Page.navigate", url=report.resolve().as_uri())
        page.wait("document.body && document.body.dataset.cedoLoaded === '1'")
        page.wait(f"{CANVAS} && {CANVAS}.dataset.drawn > 0")
        assert page.evaluate("document.body.dataset.cedoErrors") == "0", \
            page.evaluate("document.body.dataset.cedoErrorMessages")
        assert page.evaluate(f"{CANVAS}.dataset.webgl") == "1"
        rect = page.evaluate(f"(function () {{ var c = {CANVAS}; c.scrollIntoView({{block: 'center'}});"
                             "var r = c.getBoundingClientRect();"
                             "return [r.x + scrollX, r.y + scrollY, r.width, r.height]; })()")
        assert rect[2] > 600 and rect[3] > 400
        start = page.screenshot(rect, tmp_path / "start.png")
        assert _distinct_colours(start) > 50, "the replay looks blank"
        # the timeline, moved as a user drags it
        last = page.evaluate("(function () { var s = document.querySelector('.cedo-replay-frame'); s.value = s.max;"
                             "s.dispatchEvent(new Event('input')); return +s.max; })()")
        assert last > 5 and page.evaluate(f"{CANVAS}.dataset.frame") == str(last)
        end = page.screenshot(rect, tmp_path / "end.png")
        assert _changed(start, end) > 0.002, "moving the timeline did not change the picture"
        assert "of " in page.evaluate("document.querySelector('.cedo-replay-status').textContent")
        # one person instead of everyone
        page.evaluate("(function () { var p = document.querySelector('.cedo-replay-person'); p.value = '1';"
                      "p.dispatchEvent(new Event('change')); })()")
        one = page.screenshot(rect, tmp_path / "one.png")
        assert _changed(end, one) > 0.002
        status = page.evaluate("document.querySelector('.cedo-replay-status').textContent")
        assert "F50" in status and "M50" not in status
        # play, then pause
        page.evaluate("document.querySelector('.cedo-replay-play').click()")
        page.wait(f"+{CANVAS}.dataset.frame > 0 && +{CANVAS}.dataset.frame < {last}", timeout=20)
        page.evaluate("document.querySelector('.cedo-replay-play').click()")
        assert page.evaluate("document.querySelector('.cedo-replay-play').textContent") == "Play"
        # orbiting with the mouse changes the view
        x, y = rect[0] + rect[2] / 2, rect[1] + rect[3] / 2
        for kind, dx in (("mousePressed", 0), ("mouseMoved", 120), ("mouseReleased", 120)):
            page.call("Input.dispatchMouseEvent", type=kind, x=x + dx, y=y, button="left", buttons=1, clickCount=1)
        orbited = page.screenshot(rect, tmp_path / "orbited.png")
        assert _changed(one, orbited) > 0.002
        requests = [e["params"]["request"]["url"] for e in page.events
                    if e.get("method") == "Network.requestWillBeSent"]
    assert all(u.startswith(("file:", "data:")) for u in requests), requests
    assert select_designs(result)["knee"] in result.front
