"""The office workstation study (paper Fig. 14): its scene, one evaluation, the quick run."""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from ergo.sight import ScreenFace
from kinematics import InputError
from moo.study import Task, evaluate_design
from studies.office import STUDY, workstation


def test_the_workstation_scene_follows_the_design():
    design = STUDY.space.decode(STUDY.space.centre())
    scene = workstation(design)
    assert {o.name for o in scene.obstacles} >= {"desk_top", "keyboard", "mouse", "screen"}
    assert set(scene.targets) == {"mouse", "screen_centre", "screen_touch"}
    top = scene.obstacle("desk_top").aabb[1][2]
    assert top == pytest.approx(design["desk_height"])
    screen = scene.obstacle("screen")
    # tilted back: the screen's top edge is farther from the sitter than its bottom edge
    z_axis = screen.pose[:3, 2]
    assert z_axis[0] == pytest.approx(math.sin(math.radians(design["screen_tilt"])))
    # the fingertip touches the screen's face above its centre, the grip centre stands off it
    touch, centre = scene.target("screen_touch"), scene.target("screen_centre").position
    assert touch.contact.touch == "fingertip" and touch.position[2] > centre[2]
    assert touch.contact.normal[0] < 0 and (touch.position - centre) @ touch.contact.normal == pytest.approx(0.0)


def test_one_design_is_evaluated_for_both_women_and_three_tasks():
    r = evaluate_design(STUDY, STUDY.space.xl, 1)            # a low desk, a near screen
    cases = r.evaluation.cases
    assert [(c.label, c.task) for c in cases] == [(p, t) for p in ("F5", "F95")
                                                 for t in ("take_mouse", "touch_screen", "see_screen")]
    assert all(np.isfinite(list(r.objectives.values())))
    assert r.objectives["accessibility"] >= 4 and 0.0 < r.objectives["visibility"] < 1.0   # graded
    see = [c for c in cases if c.task == "see_screen"]
    assert all(c.reached and c.visible and 0.0 < c.visibility_held <= 1.0 for c in see)
    assert all(1 <= c.rula <= 7 and 0 <= c.fatigue <= 1 for c in cases)


def test_visibility_tells_a_high_screen_from_one_at_the_preferred_height():
    """Graded visibility: the screen's face seen from each woman's eyes, weighted by the field.
    A screen centre 0.45 m over the desk puts its face above the small woman's eye level; at
    0.20 m it lies below it, in the zone ISO 9241-5 asks for."""
    design = STUDY.space.decode(STUDY.space.centre())
    def see(height):
        r = evaluate_design(STUDY, dict(design, screen_height=height, screen_distance=0.35), 1)
        return r.objectives["visibility"], {c.label: c.visibility_held for c in r.evaluation.cases
                                            if c.task == "see_screen"}
    high, high_cases = see(0.45)
    low, low_cases = see(0.20)
    assert low > high + 0.1
    assert low_cases["F5"] > high_cases["F5"] + 0.3


def test_a_sight_naming_what_the_scene_lacks_is_refused_naming_the_field():
    with pytest.raises(InputError, match=r"task 'see'\.sight"):
        Task("see", effector="eyes", target=None, sight="screen")
    study = dataclasses.replace(STUDY, tasks=(Task("see", effector="eyes", target=None, sight=ScreenFace("monitor"),
                                                   active=("spine", "neck"), posture="seated"),))
    with pytest.raises(InputError, match=r"task 'see'\.sight\.obstacle.*monitor.*allowed: .*screen"):
        evaluate_design(study, STUDY.space.centre(), 1)
    desk = Task("see", effector="eyes", target=None, sight=ScreenFace("desk_top", face="+z"),
                active=("spine", "neck"), posture="seated")          # no gaze: the eyes aim at the face's centre
    study = dataclasses.replace(study, tasks=(desk,))
    assert 0 <= evaluate_design(study, STUDY.space.centre(), 1).objectives["visibility"] <= 1


def test_quick_run(tmp_path):
    out = subprocess.run([sys.executable, "-m", "studies.office", "--quick", "--out", str(tmp_path / "r"),
                          "--n-jobs", "2", "--no-progress"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = (tmp_path / "r" / "front.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[0] == "id" and header[1:7] == list(STUDY.space.names) and len(lines) >= 2   # the archive id first
