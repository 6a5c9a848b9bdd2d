"""The 3-D viewer (``cedo view``): the geometry of scenes and people as triangles, the viser
server on 127.0.0.1 for a real results folder, its callbacks called from Python, the CLI in a
real subprocess, and the page rendered in headless Chromium."""

import re
import signal
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
import trimesh

from kinematics.model import Population, planar_robot
from kinematics.scene import Scene
from moo.cli import main
from moo.report.decision import select_designs
from moo.search.results import reach_rule
from moo.study import plan_design
from moo.text import markdown_text
from moo.view import Viewer, body_meshes, scene_meshes, shape_mesh, shape_poses
from moo.view.app import INSTALL
from tests.moo import small_study
from tests.moo.browser import WireClient, assert_renders_in_chromium, needs_chromium, until
from tests.moo.trust_files import ROOT, env

STUDY_REF = "tests.moo.small_study:STUDY"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The results folder of a quick run of the small study (made once)."""
    out = tmp_path_factory.mktemp("view") / "run"
    assert main(["run", STUDY_REF, "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    return out


@pytest.fixture
def viewer(folder):
    """A started viewer of the folder; always stopped at the end."""
    v = Viewer(folder, small_study.STUDY)
    v.start()
    yield v
    v.stop()


# --------------------------------------------------------------------------- geometry
def every_kind() -> Scene:
    s = Scene("all kinds")
    s.add_box("box", (0.4, 0.2, 0.1))
    s.add_sphere("sphere", 0.1, (1.0, 0.0, 0.5))
    s.add_cylinder("cylinder", 0.05, 0.3, np.array([[1, 0, 0, -1.0], [0, 0, -1, 0.5], [0, 1, 0, 0.2], [0, 0, 0, 1]]))
    s.add_capsule("capsule", 0.04, 0.2)
    s.add_prism("prism", [[0, 0], [0.3, 0], [0.3, 0.2], [0.15, 0.35], [0, 0.2]], z=(1.0, 1.2))
    s.add_mesh("mesh", _tetrahedron())
    s.add_target("goal", (0.5, 0.5, 0.5))
    return s


def _tetrahedron():
    return trimesh.Trimesh([[2, 0, 0], [2.5, 0, 0], [2, 0.5, 0], [2, 0, 0.5]],
                           [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_every_obstacle_kind_is_a_mesh_with_the_obstacles_bounds():
    scene = every_kind()
    meshes = scene_meshes(scene)
    assert [m.name for m in meshes] == [o.name for o in scene.obstacles]
    by_name = {m.name: m for m in meshes}
    assert len(by_name["box"].faces) == 12
    assert len(by_name["mesh"].faces) == 4
    assert len(by_name["prism"].faces) == 2 * 3 + 2 * 5          # two caps of 3 triangles, 5 sides of 2
    for m, o in zip(meshes, scene.obstacles, strict=True):
        assert m.faces.max() < len(m.vertices)
        assert np.allclose(m.bounds, o.aabb, atol=2e-3), m.name      # tessellations within 2 mm
    bounds = np.array([np.min([m.bounds[0] for m in meshes], axis=0), np.max([m.bounds[1] for m in meshes], axis=0)])
    assert np.allclose(bounds, scene.bounds, atol=2e-3)


def test_a_person_is_their_segments_placed_by_forward_kinematics():
    person = list(Population.ansur_percentiles(["M50"]))[0]
    q = person.q_home.copy()
    meshes = body_meshes(person, q)
    assert len(meshes) == len(person.body.shapes)
    T = person.fk(q)
    for m, shape in zip(meshes, person.body.shapes, strict=True):
        assert len(m.faces) == len(shape_mesh(shape).faces) > 0
        p0, p1 = (p[0] for p in shape.world_segment(T))
        lo, hi = np.minimum(p0, p1) - shape.radius, np.maximum(p0, p1) + shape.radius
        assert np.allclose(m.bounds, [lo, hi], atol=2e-3), shape.name
    # a posture moves the arm's shapes and only those below the moved joint
    q2 = q.copy()
    q2[person.joints(["right_arm"])[0]] += 0.5
    moved = [not np.allclose(a, b) for a, b in zip(shape_poses(person, q), shape_poses(person, q2), strict=True)]
    assert any(moved) and not all(moved)


def test_a_planar_robot_is_its_boxes():
    robot = planar_robot((0.2, 0.2, 0.25))
    meshes = body_meshes(robot, robot.q_home)
    assert [len(m.faces) for m in meshes] == [12] * len(robot.body.shapes)
    for m, shape, pose in zip(meshes, robot.body.shapes, shape_poses(robot, robot.q_home), strict=True):
        assert np.allclose(m.vertices.mean(axis=0), pose[:3, 3])
        assert np.allclose(np.sort(m.bounds[1] - m.bounds[0]), np.sort(2 * shape.half_extents), atol=1e-9)


# --------------------------------------------------------------------------- the server and its callbacks
def test_the_server_serves_the_page_on_the_loopback_on_a_free_port(viewer):
    port = viewer.server.get_port()
    assert viewer.server.get_host() == "127.0.0.1"
    assert viewer.url == f"http://127.0.0.1:{port}/?cedo_token={viewer.token}"
    with urllib.request.urlopen(viewer.url, timeout=10) as page:
        assert page.status == 200 and b"<html" in page.read().lower()
    # the knee design is drawn: its obstacles, its target and its robot
    assert viewer.design == viewer.knee and viewer.scene is not None
    assert viewer.front[viewer.knee] == select_designs(viewer.result)["knee"]
    names = {o.name for o in viewer.scene.obstacles}
    assert names == {"post"} and len(viewer._scene_handles) >= 2
    assert len(viewer._people) == len(viewer.cases) == 1


def test_choosing_a_design_replans_it_as_the_run_did(viewer, folder):
    rows = viewer.front_rows()
    assert len(rows) == len(viewer.front) >= 1
    assert all(set(r) == {"part_x", "part_y", "accessibility", "fatigue"} for r in rows)
    for k in range(len(viewer.front)):
        viewer.choose_design(k)
        assert viewer._gui["design"].value == viewer.front_labels()[k]
        i = viewer.front[k]
        _, cases = plan_design(small_study.STUDY, viewer.result.X[i], viewer.result.seed)
        for mine, theirs in zip(viewer.cases, cases, strict=True):
            assert np.array_equal(mine.result.path, theirs.result.path)
        # the breakdown the panel shows is the one the run archived
        archived = viewer.result.breakdowns[i]
        assert [(s.label, s.task, s.status, s.reached, s.rula) for s in viewer.scores] == \
               [(c["label"], c["task"], c["status"], c["reached"], c["rula"]) for c in archived]
        assert viewer._gui["breakdown"].content == viewer.breakdown_markdown()
        assert markdown_text(viewer.scores[0].status) in viewer.breakdown_markdown()
    viewer._gui["design"].value = viewer.front_labels()[0]          # the dropdown, as a browser sets it
    assert viewer.design == 0
    with pytest.raises(Exception, match="front design"):
        viewer.choose_design(len(viewer.front))


def test_a_design_switch_frames_the_connected_browsers_camera_on_it(viewer):
    """A browser whose person orbited away is brought back: choosing a design frames its camera
    on the scene and the people (``framing`` of what is shown), as it frames a new browser's."""
    from viser._messages import ViewerCameraMessage

    from moo.view.stage import framing

    client = WireClient(viewer.server)
    handle = next(iter(viewer.server.get_clients().values()))
    client.send(ViewerCameraMessage((1.0, 0.0, 0.0, 0.0), (5.0, 5.0, 5.0), 1.0, 0.01, 100.0, 700, 1000,
                                    (3.0, 3.0, 3.0), (0.0, 0.0, 1.0)))
    until(lambda: np.allclose(handle.camera.position, (5.0, 5.0, 5.0)))
    viewer.choose_design(len(viewer.front) - 1)
    position, look_at = framing(viewer.framed_points(), float(handle.camera.fov))
    assert np.allclose(handle.camera.position, position) and np.allclose(handle.camera.look_at, look_at)
    initial = viewer.server.initial_camera
    assert np.allclose(initial.look_at, look_at)


def test_the_front_panel_says_the_reach_rule_and_marks_the_knee(folder):
    v = Viewer(folder, small_study.STUDY)                  # no server needed to read the panel's text
    assert v.front_markdown().splitlines()[0] == markdown_text(reach_rule(v.result))
    assert "constraint: everyone reaches" in v.front_markdown()
    assert "reach\\_constraint" in v.front_markdown()                 # text, never markup
    knee = select_designs(v.result)["knee"]
    assert [label.endswith(" (knee)") for label in v.front_labels()] == [i == knee for i in v.front]


def test_scrubbing_the_timeline_moves_the_person_to_that_posture(viewer):
    case = viewer.cases[0]
    assert viewer._gui["frame"].max == max(viewer.n_frames - 1, 1)
    last = len(case.result.path) - 1
    for frame in (last, last // 2, 0):
        viewer.set_frame(frame)
        poses = shape_poses(case.model, case.result.path[frame])
        for handle, pose in zip(viewer._people[0], poses, strict=True):
            assert np.allclose(handle.position, pose[:3, 3])
        assert viewer._gui["frame"].value == frame
    viewer._gui["frame"].value = last // 2                      # the slider, as a browser moves it
    assert viewer.frame == last // 2
    viewer.set_frame(10_000)                                   # held at the end
    assert viewer.frame == viewer.n_frames - 1


def test_play_and_pause(viewer):
    viewer.set_frame(0)
    assert not viewer.playing
    viewer.toggle()
    assert viewer.playing and viewer._gui["play"].label == "Pause"
    time.sleep(0.5)
    viewer.toggle()
    assert not viewer.playing and viewer._gui["play"].label == "Play"
    stopped_at = viewer.frame
    assert stopped_at > 0 or viewer.n_frames == 1
    time.sleep(0.3)
    assert viewer.frame == stopped_at


def test_one_person_or_all(tmp_path):
    out = tmp_path / "layout"
    assert main(["run", "tests.moo.small_study:LAYOUT", "--pop-size", "2", "--n-gen", "1", "--out", str(out),
                 "--n-jobs", "1", "--no-progress"]) == 0
    v = Viewer(out, small_study.LAYOUT)
    v.start()
    try:
        labels = [c.label for c in v.cases]
        assert len(set(labels)) == 3
        v._gui["person"].value = labels[1]                    # the dropdown, as a browser sets it
        assert v.person == labels[1]
        assert [all(h.visible for h in hs) for hs in v._people] == [False, True, False]
        assert [not any(h.visible for h in hs) for hs in v._people] == [True, False, True]
        v.show_person("all")
        assert v._gui["person"].value == "all"
        assert v.person == "all" and all(h.visible for hs in v._people for h in hs)
        with pytest.raises(Exception, match="allowed: all"):
            v.show_person("nobody")
    finally:
        v.stop()


def test_without_viser_the_viewer_names_the_install(folder, monkeypatch):
    monkeypatch.setitem(sys.modules, "viser", None)           # as if it were not installed
    v = Viewer(folder, small_study.STUDY)
    with pytest.raises(Exception, match=r'pip install "cedo\[view\]"') as err:
        v.start()
    assert str(err.value) == INSTALL


# --------------------------------------------------------------------------- the command line
def test_cedo_view_serves_until_interrupted(folder):
    proc = subprocess.Popen([sys.executable, "-m", "moo.cli", "view", str(folder), "--study", STUDY_REF],
                            cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        found = None
        for line in proc.stdout:                 # viser prints its banner first, then cedo its line
            found = re.search(r"viewer of .*: (http://127\.0\.0\.1:\d+/\?cedo_token=[\w-]+)", line)
            if found:
                break
        assert found, "cedo view printed no address"
        url = found.group(1)
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_cedo_view_of_a_folder_without_its_study_asks_for_it(folder, capsys):
    assert main(["view", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: view (re-planning the designs) needs the study's code: give --study")
    assert len(err.splitlines()) == 1
    assert main(["view", str(folder / "nope"), "--study", STUDY_REF]) == 2
    assert "no such folder" in capsys.readouterr().err


# --------------------------------------------------------------------------- in a browser
@needs_chromium
def test_the_page_renders_in_headless_chromium(viewer, tmp_path):
    assert_renders_in_chromium(viewer.url, tmp_path, budget_ms=5000)    # as cedo design's page: drawn within 3 s
