"""The maintenance-bay study: its shipped meshes, its scene, one evaluation, and the local
minima that the default policy resolves."""

import csv
import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from kinematics.model.hand import grip_standoff
from kinematics.planning import PlanStatus
from moo.design_scene import reach_point
from moo.study import evaluate_design, plan_design
from studies import maintenance

ROOT = Path(__file__).resolve().parents[2]
OBSTACLES = {"panel_left", "panel_right", "panel_top", "panel_bottom", "back_wall", "right_wall", "filter",
             "filter_head", "latch", "pump", "pipe", "bracket"}


@pytest.fixture(scope="module")
def centre():
    study = maintenance.STUDY
    x = study.space.centre()
    return x, evaluate_design(study, x, seed=1)


def test_the_shipped_meshes_load_through_trimesh(tmp_path):
    assert maintenance.MESH_DIR == ROOT / "studies" / "meshes"
    bracket = trimesh.load(maintenance.BRACKET_FILE, force="mesh")       # STL, millimetres
    pipe = trimesh.load(maintenance.PIPE_FILE, force="mesh")             # OBJ, metres
    for mesh in (bracket, pipe):
        assert isinstance(mesh, trimesh.Trimesh) and 0 < len(mesh.faces) <= 500
    np.testing.assert_allclose(bracket.bounds, [[0, 0, -80], [120, 190, 0]], atol=1e-3)
    np.testing.assert_allclose(pipe.bounds[1], [0.40, 0.04, 1.69], atol=1e-3)
    assert pipe.is_watertight
    # the shipped files are what write_meshes makes, and it leaves existing files alone
    written = maintenance.write_meshes(tmp_path)
    assert [p.name for p in written] == ["bracket.stl", "pipe.obj"]
    assert maintenance.write_meshes(tmp_path) == []
    for name, shipped in (("bracket.stl", bracket), ("pipe.obj", pipe)):
        made = trimesh.load(tmp_path / name, force="mesh")
        assert len(made.faces) == len(shipped.faces)
        np.testing.assert_allclose(made.bounds, shipped.bounds, atol=1e-9)


def test_the_centre_scene_has_every_obstacle_and_target():
    study = maintenance.STUDY
    design = study.space.decode(study.space.centre())
    scene = maintenance.maintenance_bay(design)
    assert {o.name for o in scene.obstacles} == OBSTACLES
    assert scene.obstacle("pipe").kind == scene.obstacle("bracket").kind == "mesh"
    # the bracket came in millimetres and is scaled to metres, on the right wall at its height
    lo, hi = scene.obstacle("bracket").aabb
    np.testing.assert_allclose(hi - lo, [0.120, 0.190, 0.080], atol=1e-9)
    assert hi[2] == pytest.approx(design["bracket_z"]) and lo[1] == pytest.approx(maintenance.WALL_Y)
    assert scene.obstacle("pipe").aabb[:, 1].mean() == pytest.approx(design["pipe_y"], abs=1e-3)
    assert set(scene.targets) == {"filter", "filter_face", "latch", "latch_face"}
    # the opening is open: its centre lies in none of the panel pieces
    centre = np.array([maintenance.PANEL_X + 0.01, design["opening_y"], design["opening_z"]])
    for o in scene.obstacles:
        if o.name.startswith("panel"):
            assert not np.all((o.aabb[0] <= centre) & (centre <= o.aabb[1])), o.name
    # the fingertips touch the filter's face; every grip centre stands off it behind the panel
    touch, face = scene.target("filter"), scene.target("filter_face").position
    assert np.array_equal(touch.position, face) and touch.contact.touch == "fingertip"
    for m in maintenance.STUDY.members:
        grip = reach_point(scene, "filter", m, "filter")
        assert face[0] - grip[0] == pytest.approx(grip_standoff(m.anthropometry, "fingertip"))
        assert grip[0] > maintenance.PANEL_X


def test_evaluate_the_centre_design(centre):
    _, result = centre
    objectives = result.objectives
    assert set(objectives) == {"accessibility", "accommodation", "visibility", "rula", "fatigue"}
    assert all(math.isfinite(v) for v in objectives.values()) and np.all(np.isfinite(result.F))
    cases = result.evaluation.cases
    assert sorted({c.label for c in cases}) == ["F5", "F50", "M50", "M95"]
    assert len(cases) == 8 and {c.task for c in cases} == {"reach_filter", "turn_latch"}
    assert 0 <= objectives["accessibility"] <= 8 and 1 <= objectives["rula"] <= 7
    assert 0 <= objectives["visibility"] <= 1 and 0 <= objectives["fatigue"] <= 1


def test_local_minima_resolved_by_the_default_policy(centre):
    x, result = centre
    resolved = [c for c in result.evaluation.cases
                if c.reached and c.interventions and any(helped for _, helped in c.interventions)]
    assert resolved, [c.as_dict() for c in result.evaluation.cases]
    # plain SOO (no policy) stops at a local minimum in those same cases (the planner's own
    # verdict, without the held posture's way in)
    plain = dataclasses.replace(maintenance.STUDY, policy=None)
    unrescued = dataclasses.replace(plain, evaluation=dataclasses.replace(plain.evaluation, predict_posture=False))
    members = sorted({c.label for c in resolved})
    _, cases = plan_design(unrescued, x, seed=1, members=members)
    status = {(c.label, c.task): c.result.status for c in cases}
    for c in resolved:
        assert status[(c.label, c.task)] is PlanStatus.NO_PATH, (c.label, c.task)
    # with it, the way to the predicted held posture reaches where plain SOO stopped short
    _, cases = plan_design(plain, x, seed=1, members=members)
    held = {(c.label, c.task): c for c in cases}
    for c in resolved:
        case = held[(c.label, c.task)]
        assert case.result.reached and case.held.predicted and not case.held.planner_reached, (c.label, c.task)


@pytest.mark.slow
def test_quick_run_end_to_end(tmp_path):
    import moo.cli

    if not hasattr(moo.cli, "study_main"):
        pytest.skip("moo.cli.study_main is not written yet")
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "studies.maintenance", "--quick", "--out", str(out),
                           "--n-jobs", "2", "--no-progress"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)   # a slower 2-core machine
    assert proc.returncode == 0, proc.stderr
    with open(out / "front.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and set(maintenance.STUDY.space.names) <= set(rows[0])
