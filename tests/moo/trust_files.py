"""A user's study file for the command-line and trust tests: one RRR robot and one triangle (the
structure of ``studies/rrr_layout.py``), with knobs to slow it down, break it or change it."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from moo.cli import main

ROOT = Path(__file__).resolve().parents[2]

TEMPLATE = '''
"""A tiny user study: one RRR robot, one triangle on a shelf."""
import time

from kinematics.planning import PlannerSettings
from kinematics.model import planar_robot
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task


def layout(design):
    {body}
    s = Scene("tiny")
    x = design["triangle_x"]
    s.add_prism("triangle", [[x, 0.30], [x + 0.08, 0.30], [x + 0.04, 0.37]], z=(-0.05, 0.05))
    s.add_target("goal", (-0.25, 0.30, 0.0))
    return s


STUDY = Study(
    name="tiny", description="A tiny user study",
    space=DesignSpace([Variable("triangle_x", -0.4, {high}, unit="m")]),
    build_scene=layout, population=[planar_robot((0.20, 0.20, 0.25))],
    tasks=[Task("reach", effector="tip", target="goal", hold_s={hold})], objectives=("accessibility", "fatigue"),
    planner=PlannerSettings(step=0.08, eps=0.02, max_steps=150, max_interventions=5),
    pop_size=4, n_gen=2, quick={quick},
)


if __name__ == "__main__":
    from moo.cli import study_main

    raise SystemExit(study_main(STUDY))
'''


def study_file(folder: Path, name: str = "tiny.py", *, body: str | None = None, sleep: float = 0.0,
               high: float = 0.4, hold: float = 0.0, quick: tuple = (4, 2)) -> Path:
    """Write the study file into ``folder``: the scene builder starts with ``body`` (default: a
    sleep of ``sleep`` seconds); the bound, the hold and the quick settings as given."""
    path = Path(folder) / name
    first = f"time.sleep({sleep!r})" if body is None else body
    text = textwrap.dedent(TEMPLATE)
    for key, value in (("{body}", first), ("{high}", repr(high)), ("{hold}", repr(hold)), ("{quick}", repr(quick))):
        text = text.replace(key, value)
    path.write_text(text)
    return path


def quick_run(root: Path) -> tuple[Path, Path]:
    """A user's study file written into ``root`` and the results folder of its quick run on one
    worker, through the command line's ``main`` in this process."""
    tiny = study_file(root)
    out = root / "run"
    assert main(["run", str(tiny), "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    return tiny, out


def cli(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """``python -m moo.cli ARGS`` in a real subprocess."""
    return subprocess.run([sys.executable, "-m", "moo.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd or ROOT, env=env())


def start(*args: str, cwd: Path | None = None) -> subprocess.Popen:
    """``python -m moo.cli ARGS`` started in its own session (so that its workers can be killed too)."""
    return subprocess.Popen([sys.executable, "-m", "moo.cli", *args], cwd=cwd or ROOT, env=env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def one_line_error(stderr: str, *needles: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), stderr
    assert "Traceback" not in stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]
