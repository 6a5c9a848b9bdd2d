"""A results folder is data: ``cedo report`` builds the report from the archive alone, nothing a
folder names is imported, resume needs the study named on the command line (or a built-in
one), and a study whose definition changed since the run is refused, naming what changed."""

import base64
import json
import shutil
import sqlite3

import pytest

from moo.cli import main
from moo.definition import PARTS, fingerprint
from moo.report.embed import page_png
from moo.search.archive import ARCHIVE, read_snapshot
from moo.search.loader import load_study
from tests.moo.trust_files import cli, one_line_error, quick_run, study_file

PAYLOAD = '''
from pathlib import Path
Path({marker!r}).write_text("the folder's code ran")
STUDY = None
'''


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A user's study file and the results folder of its quick run (made once)."""
    root = tmp_path_factory.mktemp("trust")
    tiny, out = quick_run(root)
    return tiny, out


def _copy(out, dest):
    shutil.copytree(out, dest)
    return dest


def _point_at(folder, ref):
    with sqlite3.connect(folder / ARCHIVE) as db:
        config = json.loads(db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()[0])
        config["study_ref"] = ref
        db.execute("UPDATE meta SET value = ? WHERE key = 'config'", (json.dumps(config),))


def test_the_run_records_the_study_as_data(tiny_run):
    tiny, out = tiny_run
    meta = read_snapshot(out / ARCHIVE, rows=False).meta
    assert meta["format"] == "cedo-archive/1"
    record = meta["study_record"]
    assert record["name"] == "tiny" and record["objectives"] == ["accessibility", "fatigue"]
    assert record["variables"][0] == {"name": "triangle_x", "kind": "real", "low": -0.4, "high": 0.4, "unit": "m",
                                      "choices": []}
    assert record["members"][0]["label"] == "RRR(20,20,25)" and record["tasks"][0]["name"] == "reach"
    assert meta["definition"] == fingerprint(load_study(str(tiny)))       # stable across processes
    assert set(meta["definition"]["parts"]) == set(PARTS)


@pytest.mark.parametrize("where", ["file", "module", "builtin_lookalike"])
def test_a_folder_pointing_at_its_own_code_never_runs_it(tiny_run, tmp_path, where):
    _, out = tiny_run
    folder = _copy(out, tmp_path / "received")
    marker = tmp_path / "marker"
    payload = PAYLOAD.format(marker=str(marker))
    if where == "file":
        (folder / "payload.py").write_text(payload)
        ref = f"{folder / 'payload.py'}:STUDY"
    elif where == "module":
        (folder / "payload.py").write_text(payload)
        ref = "payload:STUDY"
    else:               # a "studies" package inside the folder, first on sys.path when run from there
        (folder / "studies").mkdir()
        (folder / "studies" / "__init__.py").write_text(payload)
        (folder / "studies" / "payload.py").write_text(payload)
        ref = "studies.payload:STUDY"
    _point_at(folder, ref)
    (folder / "report.html").unlink()
    report = cli("report", str(folder), cwd=folder)
    assert report.returncode == 0, report.stderr
    assert not marker.exists()
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert "tiny" in page and 'id="design-' in page
    resumed = cli("resume", str(folder), "--n-jobs", "1", cwd=folder)
    assert resumed.returncode == 2
    line = one_line_error(resumed.stderr, "needs the study's code", "--study", ref)
    assert "payload" in line
    assert not marker.exists()


def test_the_report_keeps_the_runs_pictures_and_redraws_them_with_study(tiny_run, tmp_path, capsys):
    tiny, out = tiny_run
    folder = _copy(out, tmp_path / "again")
    knee = folder / "plots" / "design_knee.png"
    data = base64.b64encode(page_png(knee)).decode("ascii")
    replay = (folder / "plots" / "replay_knee.json").read_text(encoding="utf-8")
    (folder / "report.html").unlink()
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert data in page                                                       # embedded as the run drew it
    assert replay.replace("<", "\\u003c") in page                               # and its 3-D replay
    knee.unlink()
    assert main(["report", str(folder)]) == 0
    assert "(cedo report --study FILE_OR_NAME)" in (folder / "report.html").read_text(encoding="utf-8")
    assert not knee.exists()
    assert main(["report", str(folder), "--study", str(tiny)]) == 0         # re-planned with the study's code
    assert knee.is_file()
    capsys.readouterr()


def test_resume_of_a_file_study_needs_study(tiny_run, tmp_path, capsys):
    tiny, out = tiny_run
    folder = _copy(out, tmp_path / "cut")
    with sqlite3.connect(folder / ARCHIVE) as db:                 # as if killed in generation 2
        db.execute("DELETE FROM evaluations WHERE id > 4")
        db.execute("DELETE FROM generations WHERE generation > 1")
    (folder / "front.csv").unlink()
    assert main(["resume", str(folder), "--n-jobs", "1", "--no-progress"]) == 2
    one_line_error(capsys.readouterr().err, "resume needs the study's code", f"--study {tiny.resolve()}",
                   f"the run used {tiny.resolve()}:STUDY")
    assert main(["resume", str(folder), "--study", str(tiny), "--n-jobs", "1", "--no-progress"]) == 0
    assert (folder / "front.csv").read_text() == (out / "front.csv").read_text()


@pytest.mark.parametrize("change, said", [
    (dict(high=0.35), "the design space changed"),
    (dict(sleep=0.001), "the scene builder's code changed"),
    (dict(hold=5.0), "the tasks changed"),
])
def test_a_changed_study_is_refused_naming_what_changed(tiny_run, tmp_path, capsys, change, said):
    _, out = tiny_run
    folder = _copy(out, tmp_path / "changed")
    changed = study_file(tmp_path, "changed.py", **change)
    before = (folder / ARCHIVE).read_bytes()
    assert main(["resume", str(folder), "--study", str(changed), "--n-jobs", "1", "--no-progress"]) == 2
    line = one_line_error(capsys.readouterr().err, "tiny", said, "resume")
    assert sum(name in line for name in PARTS.values()) == 1             # only what changed
    assert main(["report", str(folder), "--study", str(changed)]) == 2
    one_line_error(capsys.readouterr().err, said)
    assert (folder / ARCHIVE).read_bytes() == before
