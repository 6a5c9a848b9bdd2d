"""The frictions a new user met (issue 12, item 6): mesh paths beside the study file, ``pose``
importable as the README uses it, ``evaluate_design`` with a dict, ``run_and_report(out=...)``
writing the CLI's plots and report (the search's ``run_study`` writes none), ``--debug``
showing the study code's traceback, and a failed run leaving no empty archive behind."""

from __future__ import annotations

import ast
import builtins
import importlib
import os
import pickle
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh

from kinematics.errors import InputError
from moo.report.outputs import run_and_report
from moo.search.archive import ARCHIVE
from moo.search.loader import load_study
from moo.search.run import run_study
from moo.study import build_scene, evaluate_design
from tests.moo.small_study import STUDY

ROOT = Path(__file__).resolve().parents[2]

STUDY_SOURCE = '''\
from kinematics.model import planar_robot
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene, pose
from moo.space import DesignSpace, Variable
from moo.study import Study, Task


def bay(design):
    s = Scene("bay")
    s.add_mesh_file("box", "meshes/box.obj", pose=pose(design["x"], 0.35, 0.0))
    s.add_target("part", (0.3, 0.2, 0.0))
    return s


STUDY = Study(name="bay", space=DesignSpace([Variable("x", -0.4, 0.4, unit="m")]), build_scene=bay,
              population=[planar_robot((0.2, 0.2, 0.25))], tasks=[Task("pick", effector="tip", target="part",
                                                                       hold_s=20.0)],
              objectives=("accessibility", "fatigue"),
              planner=PlannerSettings(step=0.08, eps=0.02, max_steps=300, max_interventions=10),
              pop_size=4, n_gen=1, quick=(4, 1))
'''


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "moo.cli", *args], cwd=cwd, env=env(), capture_output=True,
                          text=True, timeout=300)


@pytest.fixture
def study_dir(tmp_path) -> Path:
    d = tmp_path / "project"
    (d / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(d / "meshes" / "box.obj")
    (d / "bay.py").write_text(STUDY_SOURCE)
    return d


# --------------------------------------------------------------------------- mesh paths
def test_a_relative_mesh_path_resolves_beside_the_study_file(study_dir, tmp_path, monkeypatch):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)           # no meshes/ here: a cwd-relative path fails
    study = load_study(f"{study_dir / 'bay.py'}:STUDY")
    scene = build_scene(study, {"x": 0.1})
    lo, hi = np.asarray(scene.obstacle("box").aabb).reshape(2, 3)
    np.testing.assert_allclose((lo + hi) / 2, (0.1, 0.35, 0.0), atol=1e-9)
    # on a worker: the study travels by value and its builder still finds the file
    code = ("import pickle, sys; from moo.study import build_scene; s = pickle.load(sys.stdin.buffer); "
            "print(len(build_scene(s, {'x': 0.0}).obstacles))")
    done = subprocess.run([sys.executable, "-c", code], input=pickle.dumps(study), cwd=elsewhere, env=env(),
                          capture_output=True, timeout=120)
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout.decode().strip() == "1"


def test_the_maintenance_study_finds_its_meshes_from_any_directory(tmp_path):
    code = ("from moo.study import build_scene; from studies.maintenance import STUDY; "
            "s = build_scene(STUDY, STUDY.space.decode(STUDY.space.centre())); "
            "print(sorted(o.name for o in s.obstacles if o.name in ('pipe', 'bracket')))")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env(), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['bracket', 'pipe']"


def test_an_absolute_path_and_a_missing_relative_one(study_dir):
    from kinematics.scene import Scene

    s = Scene().add_mesh_file("abs", study_dir / "meshes" / "box.obj")
    assert s.obstacle("abs") is not None
    with pytest.raises(InputError, match=re.escape(str(Path(__file__).parent / "meshes" / "none.obj"))):
        Scene().add_mesh_file("m", "meshes/none.obj")     # named where it was looked for


# --------------------------------------------------------------------------- the README's names
PUBLIC = ["kinematics", "kinematics.scene", "kinematics.model", "kinematics.planning", "moo.study", "moo.space",
          "moo.cli", "ergo.evaluate", "ergo.sight"]


def _free_names(code: str) -> set[str]:
    tree = ast.parse(code)
    bound, used = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            (bound if isinstance(node.ctx, ast.Store) else used).add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            bound.add(node.name)
            bound.update(a.arg for a in node.args.args) if isinstance(node, ast.FunctionDef) else None
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            bound.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
    return used - bound - set(dir(builtins)) - {"s", "design"}


def _imported_names(code: str) -> list[tuple[str, str]]:
    """(module, name) of every ``from module import name`` in a block (cedo's modules only)."""
    return [(node.module, a.name) for node in ast.walk(ast.parse(code))
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0
            and node.module.split(".")[0] in ("kinematics", "ergo", "moo", "studies") for a in node.names]


def test_every_name_the_readme_examples_use_is_exported():
    # The README is a start; the examples it used to hold live in docs/ now: read both.
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    blocks = [b for page in pages for b in re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)]
    assert blocks
    names = set().union(*(_free_names(b) for b in blocks))
    imported = [pair for b in blocks for pair in _imported_names(b)]
    assert "pose" in names | {n for _, n in imported}          # the examples place obstacles with it
    exported = {}
    for module in PUBLIC:
        m = importlib.import_module(module)
        for n in getattr(m, "__all__", [n for n in vars(m) if not n.startswith("_")]):
            exported.setdefault(n, module)
    missing = sorted(n for n in names if n not in exported)
    assert not missing, f"README/docs names not exported by cedo's modules: {missing}"
    unknown = sorted(f"{m}.{n}" for m, n in imported if not hasattr(importlib.import_module(m), n))
    assert not unknown, f"README/docs examples import names that do not exist: {unknown}"
    from kinematics.scene import pose

    T = pose(0.5, -0.2, 1.1)
    np.testing.assert_array_equal(T[:3, 3], (0.5, -0.2, 1.1))
    np.testing.assert_allclose(pose(0, 0, 0, 0.3)[:3, :3] @ pose(0, 0, 0, -0.3)[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(pose(yaw=np.pi / 2)[:3, :3] @ (1, 0, 0), (0, 1, 0), atol=1e-15)


# --------------------------------------------------------------------------- evaluate_design
def test_evaluate_design_takes_the_variables_by_name():
    by_vector = evaluate_design(STUDY, np.array([0.2, 0.3]), seed=4)
    by_name = evaluate_design(STUDY, {"part_x": 0.2, "part_y": 0.3}, seed=4)
    np.testing.assert_array_equal(by_name.x, by_vector.x)
    np.testing.assert_array_equal(by_name.F, by_vector.F)
    assert by_name.design == by_vector.design
    with pytest.raises(InputError, match="part_z"):
        evaluate_design(STUDY, {"part_x": 0.2, "part_y": 0.3, "part_z": 1.0}, seed=4)
    with pytest.raises(InputError, match="missing: part_y"):
        evaluate_design(STUDY, {"part_x": 0.2}, seed=4)


# --------------------------------------------------------------------------- run_and_report(out=...)
def test_run_and_report_with_a_folder_writes_the_plots_and_report_of_the_cli(tmp_path):
    out = tmp_path / "run"
    run_and_report(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=out)
    assert (out / "report.html").is_file() and (out / "front.csv").is_file()
    pngs = sorted(p.name for p in (out / "plots").glob("*.png"))
    assert "objectives.png" in pngs and "hypervolume.png" in pngs and any(p.startswith("design_") for p in pngs)
    quiet = tmp_path / "quiet"
    run_and_report(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=quiet, report=False)
    assert not (quiet / "report.html").exists() and not (quiet / "plots").exists()
    search = tmp_path / "search"          # the search alone knows nothing of the report
    run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=search)
    assert (search / "front.csv").is_file() and not (search / "report.html").exists()


# --------------------------------------------------------------------------- --debug
BROKEN_AT_LOAD = '''\
from kinematics.scene import Scene


def bay(design):
    s = Scene("bay")
    return s.add_box("b", (1.0, 1.0, 1.0)) if design else 1 / 0


bay({})
'''

BAD_INPUT_AT_LOAD = '''\
from kinematics.scene import Scene


def bay(design):
    s = Scene("bay")
    s.add_box("b", (1.0, -1.0, 1.0))
    return s


bay({})
'''


@pytest.mark.parametrize(("source", "kind", "line"), [(BROKEN_AT_LOAD, "ZeroDivisionError", 6),
                                                      (BAD_INPUT_AT_LOAD, "InputError", 6)])
def test_debug_shows_the_traceback_of_the_study_code(tmp_path, source, kind, line):
    path = tmp_path / "broken.py"
    path.write_text(source)
    plain = cli("run", str(path), "--quick", "--out", str(tmp_path / "r1"))
    assert plain.returncode == 2
    lines = plain.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in plain.stderr
    debug = cli("run", str(path), "--quick", "--out", str(tmp_path / "r2"), "--debug")
    assert debug.returncode == 2
    assert "Traceback (most recent call last)" in debug.stderr
    assert f'File "{path}", line {line}, in bay' in debug.stderr and kind in debug.stderr
    assert debug.stderr.strip().splitlines()[-1].startswith("error: ")


def test_the_one_line_loading_error_names_the_study_file_line(tmp_path):
    path = tmp_path / "broken.py"
    path.write_text(BROKEN_AT_LOAD)
    with pytest.raises(InputError, match=r"raised ZeroDivisionError while loading at line 6"):
        load_study(f"{path}:STUDY")


# --------------------------------------------------------------------------- no empty archive
def test_a_run_stopped_by_bad_settings_leaves_no_empty_archive(tmp_path):
    new = tmp_path / "new"
    with pytest.raises(InputError, match="n_jobs"):
        run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=0, out=new)
    assert not new.exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="n_jobs"):
        run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=0, out=kept)
    assert sorted(p.name for p in kept.iterdir() if p.name != ".cedo.lock") == ["notes.txt"]
    existing = tmp_path / "existing"
    existing.mkdir()
    with pytest.raises(InputError, match="n_jobs"):
        run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=0, out=existing)
    assert existing.is_dir() and not (existing / ARCHIVE).exists()      # a folder that was there stays


def test_the_cli_leaves_no_folder_when_the_run_fails_before_evaluating(tmp_path, study_dir):
    out = tmp_path / "never"
    done = cli("run", str(study_dir / "bay.py"), "--quick", "--out", str(out), "--scheduler", "tcp://127.0.0.1:1")
    assert done.returncode == 2 and "scheduler" in done.stderr
    assert not out.exists()


def test_a_run_whose_designs_all_failed_keeps_its_archive(tmp_path):
    from tests.moo.small_study import BROKEN

    out = tmp_path / "broken"
    with pytest.raises(Exception, match="every design failed"):
        run_study(BROKEN, seed=1, pop_size=4, n_gen=1, n_jobs=1, out=out)
    assert (out / ARCHIVE).is_file()        # the failures are there for 'cedo resume --retry-failed'


def test_source_of_the_study_template_is_valid():
    compile(textwrap.dedent(STUDY_SOURCE), "bay.py", "exec")
