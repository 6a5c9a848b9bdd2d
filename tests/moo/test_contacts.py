"""Targets where the hand touches (Scene.add_contact) and point targets inside the hand's
clearance (moo.design_scene): each person's grip centre from their own hand, and a clear
InputError when the study is loaded or run, on the command line one line and exit status 2."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from kinematics import InputError
from kinematics.model import Population
from kinematics.model.hand import grip_standoff, hand_clearance
from kinematics.model.robots import PAPER_LENGTHS, planar_robot
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.design_scene import check_targets, reach_point
from moo.search.loader import load_study
from moo.search.run import run_study
from moo.space import DesignSpace, Variable
from moo.study import Study, Task, evaluate_design

ROOT = Path(__file__).resolve().parents[2]
PEOPLE = Population.ansur_percentiles(["F5", "M95"], posture="seated")
MOUSE_TOP = 0.735                     # the mouse's top face: a 3.5 cm mouse on a 0.70 m desk


def desk(design: dict, *, above: float | None = None) -> Scene:
    """A desk and a mouse; the target on the mouse's top: a contact, or a point ``above`` it."""
    s = Scene("desk")
    s.add_box("desk_top", (0.8, 1.4, 0.03), _at(0.85, -0.1, 0.685))
    s.add_box("mouse", (0.10, 0.06, 0.035), _at(design["mouse_x"], -0.25, 0.7175))
    if above is None:
        s.add_contact("mouse", (design["mouse_x"], -0.25, MOUSE_TOP))
    else:
        s.add_target("mouse", (design["mouse_x"], -0.25, MOUSE_TOP + above))
    return s


def on_the_mouse(design: dict) -> Scene:
    return desk(design, above=0.005)                # 5 mm above the top: inside every hand


def over_the_mouse(design: dict) -> Scene:
    return desk(design, above=0.06)                 # a grasp point well clear of the hand


def _at(x: float, y: float, z: float) -> np.ndarray:
    P = np.eye(4)
    P[:3, 3] = x, y, z
    return P


def study(build, population=PEOPLE) -> Study:
    return Study(name="mouse", space=DesignSpace([Variable("mouse_x", 0.50, 0.70, unit="m")]), build_scene=build,
                 population=population,
                 tasks=[Task("take_mouse", effector="right_hand", target="mouse", active=("spine", "right_arm"),
                             posture="seated", load_kg=0.1, hold_s=60.0)],
                 objectives=("accessibility", "rula", "fatigue"),
                 planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20), pop_size=4,
                 n_gen=1)


def test_each_person_grips_the_mouse_by_their_own_hand():
    scene = desk({"mouse_x": 0.6})
    f5, m95 = PEOPLE
    points = [reach_point(scene, "mouse", m, "target") for m in (f5, m95)]
    for m, p in zip((f5, m95), points, strict=True):
        assert p == pytest.approx([0.6, -0.25, MOUSE_TOP + grip_standoff(m.anthropometry, "palm")])
    assert points[1][2] > points[0][2]                                        # the larger hand stands higher
    robot = planar_robot(PAPER_LENGTHS[0])
    assert reach_point(scene, "mouse", robot, "target").tolist() == [0.6, -0.25, MOUSE_TOP]  # a tip: the point
    assert reach_point(scene, (0.1, 0.2, 0.3), m95, "target").tolist() == [0.1, 0.2, 0.3]


def test_a_contact_is_reached_and_held_clear_of_the_mouse():
    result = evaluate_design(study(desk), {"mouse_x": 0.6}, 1)
    assert all(c.reached for c in result.evaluation.cases), [c.status for c in result.evaluation.cases]
    assert all(c.held_posture == "predicted" for c in result.evaluation.cases)


def test_a_point_inside_the_hands_clearance_is_an_input_error_at_load_and_run():
    bad = study(on_the_mouse)
    with pytest.raises(InputError) as info:
        check_targets(bad)
    message = str(info.value)
    assert "task 'take_mouse'.target" in message and "'mouse'" in message and "M95" in message
    assert f"{hand_clearance(PEOPLE[1].anthropometry):.4f}" in message and "add_contact" in message
    with pytest.raises(InputError, match="add_contact"):
        run_study(bad, seed=1, pop_size=2, n_gen=1, n_jobs=1, progress=False)
    check_targets(study(over_the_mouse))                  # clear of every hand: no error
    check_targets(study(desk))                            # a contact is placed off the surface: no error


def test_the_check_is_the_widest_hands():
    # 2 cm above the mouse clears F5's half thickness (12 mm) and M95's (17 mm); 15 mm only F5's
    def fifteen_mm(design: dict) -> Scene:
        return desk(design, above=0.015)

    check_targets(study(fifteen_mm, Population.ansur_percentiles(["F5"], posture="seated")))
    with pytest.raises(InputError, match="M95"):
        check_targets(study(fifteen_mm))


STUDY_FILE = '''
import numpy as np
from kinematics.model import Population
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task


def desk(design):
    s = Scene("desk")
    s.add_box("mouse", (0.10, 0.06, 0.035), np.array([[1, 0, 0, design["x"]], [0, 1, 0, -0.25],
                                                        [0, 0, 1, 0.7175], [0, 0, 0, 1.0]]))
    s.add_target("mouse", (design["x"], -0.25, 0.736))     # on the mouse's top: inside the hand
    return s


STUDY = Study(name="touching", space=DesignSpace([Variable("x", 0.5, 0.7)]), build_scene=desk,
              population=Population.ansur_percentiles(["F5"], posture="seated"),
              tasks=[Task("take_mouse", effector="right_hand", target="mouse", posture="seated")],
              objectives=("accessibility", "rula"), quick=(4, 1))
'''


def test_the_command_line_says_so_in_one_line(tmp_path):
    path = tmp_path / "touching.py"
    path.write_text(textwrap.dedent(STUDY_FILE))
    with pytest.raises(InputError, match="add_contact"):
        load_study(str(path))
    out = subprocess.run([sys.executable, "-m", "moo.cli", "run", str(path), "--quick", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in out.stderr
    assert "take_mouse" in lines[0] and "add_contact" in lines[0]
    assert not (tmp_path / "r").exists()


def test_a_grasp_point_the_planner_reaches_is_held_more_comfortably_than_its_end():
    # a point target: the planner goes to the point itself, so its end does the task, and the
    # held posture is kept only when it is more comfortable
    result = evaluate_design(study(over_the_mouse), {"mouse_x": 0.6}, 1)
    for c in result.evaluation.cases:
        assert c.reached and c.planner_reached is True
        if c.held_posture == "predicted":
            assert c.discomfort < c.planner_discomfort
    assert any(c.held_posture == "predicted" for c in result.evaluation.cases)
