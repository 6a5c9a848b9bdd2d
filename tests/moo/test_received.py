"""A received results folder is hostile until checked (issue 26): a corpus of tampered folders
run through ``cedo report``, ``cedo resume`` and the view's loader. Each gives exit 2 and one
line on stderr (or a clean success where the value is harmless, with every planted string
escaped), never a traceback, and never writes outside the folder."""

import json
import math
import os
import shutil
import sqlite3
from pathlib import Path

import pytest

from kinematics.errors import InputError
from moo.cli import main
from moo.search.archive import ARCHIVE
from moo.search.loader import load_study
from moo.search.results import result_from_archive
from tests.moo.trust_files import one_line_error, quick_run

MARK = '<img src=x onerror="document.title=1" id=planted>'
ANSI = "\x1b]52;c;cGF5bG9hZA==\x07\x1b[2J"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A user's study file and the results folder of its quick run (made once)."""
    root = tmp_path_factory.mktemp("received")
    tiny, out = quick_run(root)
    return tiny, out


# --------------------------------------------------------------------------- the tampering
def sql(statement, *params):
    def change(folder, outside):
        with sqlite3.connect(folder / ARCHIVE) as db:
            db.execute(statement, params)
        db.close()
    return change


def meta(key, edit):
    """Replace meta[key] by edit(value) (JSON), or by raw text when edit returns a str starting with '!'."""
    def change(folder, outside):
        with sqlite3.connect(folder / ARCHIVE) as db:
            value = json.loads(db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()[0])
            new = edit(value)
            raw = new[1:] if isinstance(new, str) and new.startswith("!") else json.dumps(new)
            db.execute("UPDATE meta SET value = ? WHERE key = ?", (raw, key))
        db.close()
    return change


def config(**values):
    return meta("config", lambda c: {**c, **values})


def link(name, target="victim.txt"):
    def change(folder, outside):
        path = folder / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)
        path.symlink_to(outside / target)
    return change


def replace(name, data):
    def change(folder, outside):
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)
        if data is None:
            path.mkdir()
        elif data == "fifo":
            os.mkfifo(path)
        else:
            path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return change


def study_json(edit):
    def change(folder, outside):
        doc = json.loads((folder / "study.json").read_text())
        new = edit(doc)
        (folder / "study.json").write_text(new if isinstance(new, str) else json.dumps(new))
    return change


def replay(edit):
    def change(folder, outside):
        path = folder / "plots" / "replay_knee.json"
        doc = json.loads(path.read_text())
        new = edit(doc)
        path.write_text(new if isinstance(new, str) else json.dumps(new))
    return change


def _set(doc, key, value):
    doc[key] = value
    return doc


def _history(value):
    return lambda d: _set(d, "history", [{**d["history"][0], "hypervolume": value}] + d["history"][1:])


EVAL = "UPDATE evaluations SET {} = ? WHERE id = 1"
ERROR, OK, EITHER = "error", "ok", "either"

CASES = {
    # symlinks and wrong kinds where cedo writes its own files
    "report.html link": (link("report.html"), ERROR),
    "report.html dangling .pth link": (link("report.html", "site/evil.pth"), ERROR),
    "study.json link": (link("study.json"), ERROR),
    "front.csv link": (link("front.csv"), ERROR),
    "plots link": (link("plots", "plots_elsewhere"), ERROR),
    "objectives.png link": (link("plots/objectives.png"), ERROR),
    "hypervolume.png link": (link("plots/hypervolume.png"), ERROR),
    "design_knee.png link": (link("plots/design_knee.png"), ERROR),
    "replay link": (link("plots/replay_knee.json"), ERROR),
    "lock link": (link(".cedo.lock"), ERROR),
    "archive -wal link": (link(ARCHIVE + "-wal"), ERROR),
    "archive -shm link": (link(ARCHIVE + "-shm"), ERROR),
    "report.html a folder": (replace("report.html", None), ERROR),
    "study.json a folder": (replace("study.json", None), ERROR),
    "plots a file": (replace("plots", "not a folder"), ERROR),
    "lock a fifo": (replace(".cedo.lock", "fifo"), ERROR),
    # markup and escape codes in every text field
    "failure message markup": (sql("INSERT INTO failures VALUES ('k', 1, '[0.1]', ?, ?, 'tb', 0.5, 1.0)",
                                   json.dumps({"triangle_x": 0.1}), MARK), EITHER),
    "failure design markup": (sql("INSERT INTO failures VALUES ('k', 1, '[0.1]', ?, 'm', 'tb', 0.5, 1.0)",
                                  json.dumps({"triangle_x": MARK})), EITHER),
    "failure generation markup": (sql("INSERT INTO failures VALUES ('k', ?, '[0.1]', '{}', 'm', 'tb', 0.5, 1.0)",
                                      MARK), ERROR),
    "event kind markup": (sql("INSERT INTO events (created, generation, kind, detail, n_designs) "
                              "VALUES (1.0, 1, ?, 'd', 1)", MARK), EITHER),
    "event detail markup": (sql("INSERT INTO events (created, generation, kind, detail, n_designs) "
                                "VALUES (1.0, 1, 'worker_died', ?, 1)", MARK), EITHER),
    "event generation markup": (sql("INSERT INTO events (created, generation, kind, detail, n_designs) "
                                    "VALUES (1.0, ?, 'worker_died', 'd', 1)", MARK), ERROR),
    "event n_designs markup": (sql("INSERT INTO events (created, generation, kind, detail, n_designs) "
                                   "VALUES (1.0, 1, 'worker_died', 'd', ?)", MARK), ERROR),
    "event created text": (sql("INSERT INTO events (created, generation, kind, detail, n_designs) "
                               "VALUES (?, 1, 'worker_died', 'd', 1)", "yesterday"), ERROR),
    "study_ref escape codes": (config(study_ref="/x.py:STUDY" + ANSI), EITHER),
    "study_ref markup": (config(study_ref=MARK), EITHER),
    "study name markup": (meta("study_record", lambda r: {**r, "name": MARK}), EITHER),
    "description with newlines": (meta("study_record", lambda r: {**r, "description": "a\nimport os\n" + MARK}),
                                  EITHER),
    "variable unit markup": (meta("study_record", lambda r: {**r, "variables": [
        {**r["variables"][0], "unit": MARK}]}), EITHER),
    "member label markup": (meta("study_record", lambda r: {**r, "members": [
        {**r["members"][0], "label": MARK}]}), EITHER),
    "breakdown status markup": (sql(EVAL.format("breakdown"), json.dumps([{"label": "a", "task": "reach",
                                                                         "status": MARK, "reached": True}])),
                                EITHER),
    "design value markup": (sql(EVAL.format("design"), json.dumps({"triangle_x": MARK})), EITHER),
    # wrong types, NaN, infinities, ragged and huge vectors in the archive
    "x not JSON": (sql(EVAL.format("x"), "[0.1,"), ERROR),
    "x a string": (sql(EVAL.format("x"), json.dumps("0.1")), ERROR),
    "x an integer column": (sql(EVAL.format("x"), 3), ERROR),
    "x too short": (sql(EVAL.format("x"), "[]"), ERROR),
    "x too long": (sql(EVAL.format("x"), json.dumps([0.1] * 5)), ERROR),
    "x NaN": (sql(EVAL.format("x"), "[NaN]"), ERROR),
    "x a string element": (sql(EVAL.format("x"), '["0.1"]'), ERROR),
    "F NaN": (sql(EVAL.format("F"), "[NaN, 0.5]"), ERROR),
    "F every row NaN": (sql("UPDATE evaluations SET F = '[NaN, NaN]'"), ERROR),
    "F infinite": (sql(EVAL.format("F"), "[-Infinity, 0.5]"), ERROR),
    "F ragged": (sql(EVAL.format("F"), "[1.0]"), ERROR),
    "F nested": (sql(EVAL.format("F"), "[[1.0], [2.0]]"), ERROR),
    "F huge number": (sql(EVAL.format("F"), "[1e999, 0.5]"), ERROR),
    "G too long": (sql(EVAL.format("G"), json.dumps([0.0] * 7)), ERROR),
    "G text": (sql(EVAL.format("G"), json.dumps(["none"])), ERROR),
    "design not an object": (sql(EVAL.format("design"), "[1, 2]"), ERROR),
    "design other names": (sql(EVAL.format("design"), json.dumps({"other": 0.1})), ERROR),
    "breakdown not a list": (sql(EVAL.format("breakdown"), json.dumps({"a": 1})), ERROR),
    "breakdown huge": (sql(EVAL.format("breakdown"), json.dumps([{}] * 5000)), ERROR),
    "seconds text": (sql(EVAL.format("seconds"), "fast"), ERROR),
    "generation text": (sql(EVAL.format("generation"), MARK), ERROR),
    "objectives not an object": (sql(EVAL.format("objectives"), "3"), ERROR),
    "deep nesting": (sql(EVAL.format("breakdown"), "[" * 100_000 + "]" * 100_000), ERROR),
    # meta
    "seed text": (meta("seed", lambda v: "one"), ERROR),
    "seed negative": (meta("seed", lambda v: -1), ERROR),
    "seed huge": (meta("seed", lambda v: 10**30), ERROR),
    "pop_size 1e8": (config(pop_size=10**8), ERROR),
    "pop_size text": (config(pop_size="4"), ERROR),
    "n_gen 1e9": (config(n_gen=10**9), ERROR),
    "n_jobs text": (config(n_jobs="all"), ERROR),
    "backend unknown": (config(backend="evil"), ERROR),
    "config not an object": (meta("config", lambda v: [1]), ERROR),
    "meta value not JSON": (meta("seed", lambda v: "!{not json"), ERROR),
    "study record not an object": (meta("study_record", lambda v: "tiny"), ERROR),
    "study record variables huge": (meta("study_record", lambda r: {**r, "variables": [r["variables"][0]] * 20000}),
                                    ERROR),
    "study record variables wrong": (meta("study_record", lambda r: {**r, "variables": [{"name": 1}]}), ERROR),
    # generations and failures
    "generation X ragged": (sql("UPDATE generations SET X = '[[0.1], [0.2, 0.3]]' WHERE generation = 1"), ERROR),
    "generation objectives NaN": (sql("UPDATE generations SET F = '[[NaN, 1.0]]' WHERE generation = 1"), ERROR),
    "generation count text": (sql("UPDATE generations SET n_evaluations = 'x' WHERE generation = 1"), ERROR),
    "failure x not JSON": (sql("INSERT INTO failures VALUES ('k', 1, '[0.1', '{}', 'm', 'tb', 0.5, 1.0)"), ERROR),
    "failure message an integer": (sql("INSERT INTO failures VALUES ('k', 1, '[0.1]', '{}', 5, 'tb', 0.5, 1.0)"),
                                   EITHER),            # a TEXT column: SQLite stores the 5 as '5'
    "failure traceback a blob": (sql("INSERT INTO failures VALUES ('k', 1, '[0.1]', '{}', 'm', ?, 0.5, 1.0)",
                                     b"\x00\xff"), ERROR),
    # study.json
    "study.json not JSON": (study_json(lambda d: "{not json"), ERROR),
    "study.json a list": (study_json(lambda d: [1, 2]), ERROR),
    "study.json NaN hypervolume": (study_json(_history(math.nan)), ERROR),
    "study.json history text": (study_json(lambda d: _set(d, "history", ["gen 1"])), ERROR),
    "study.json versions a number": (study_json(lambda d: _set(d, "versions", 3)), ERROR),
    "study.json seconds text": (study_json(lambda d: _set(d, "seconds", "long")), ERROR),
    "study.json binary": (replace("study.json", b"\xff\xfe\x00garbage"), ERROR),
    # the replay file and the kept pictures
    "replay not JSON": (replay(lambda d: "{"), ERROR),
    "replay legend url": (replay(lambda d: _set(d, "legend", [["url(https://example.com/x)", "x"]])), ERROR),
    "replay legend css": (replay(lambda d: _set(d, "legend", [["red;background:url(//e.com)", "x"]])), ERROR),
    "replay legend markup": (replay(lambda d: _set(d, "legend", [["#fff", MARK]])), EITHER),
    "replay title markup": (replay(lambda d: _set(d, "title", MARK + "</script><script>1</script>")), EITHER),
    "replay person markup": (replay(lambda d: _set(d, "people", [MARK])), EITHER),
    "replay scene colour": (replay(lambda d: _set(d, "trace_colour", "expression(alert(1))")), ERROR),
    "replay n_frames text": (replay(lambda d: _set(d, "n_frames", "9")), ERROR),
    "replay n_frames huge": (replay(lambda d: _set(d, "n_frames", 10**12)), ERROR),
    "replay blob out of range": (replay(lambda d: _set(d, "cases", [{**d["cases"][0], "steps": {
        **d["cases"][0]["steps"], "blob": 10**6}}])), ERROR),
    "replay shape mismatch": (replay(lambda d: _set(d, "cases", [{**d["cases"][0], "positions": {
        **d["cases"][0]["positions"], "shape": [10**6, 3]}}])), ERROR),
    "replay blob not base64": (replay(lambda d: _set(d, "blobs", ["<script>"] + d["blobs"][1:])), ERROR),
    "replay people not a list": (replay(lambda d: _set(d, "people", "everyone")), ERROR),
    "replay other format": (replay(lambda d: _set(d, "format", "x")), ERROR),
    "knee picture not a PNG": (replace("plots/design_knee.png", b"GIF89a not a png"), ERROR),
    "knee picture truncated": (lambda folder, outside: (folder / "plots" / "design_knee.png").write_bytes(
        (folder / "plots" / "design_knee.png").read_bytes()[:200]), ERROR),
}


# what resume must refuse too (it reads these, and rewrites none of them before)
RESUME_REFUSES = ("link", "a folder", "a fifo", "plots a file", "F ", "x ", "G ", "pop_size", "n_gen", "seed",
                  "study.json", "generation text", "failure generation", "failure x", "event generation",
                  "event n_designs", "event created")


def _outside_state(outside: Path) -> dict:
    return {str(p.relative_to(outside)): (p.read_bytes() if p.is_file() else None) for p in outside.rglob("*")}


@pytest.fixture
def received(run, tmp_path):
    """A copy of the run's folder and an outside folder that nothing may touch."""
    _, out = run
    folder = tmp_path / "received"
    shutil.copytree(out, folder, symlinks=True)
    (folder / ".cedo.lock").unlink(missing_ok=True)
    outside = tmp_path / "outside"
    (outside / "plots_elsewhere").mkdir(parents=True)
    (outside / "site").mkdir()
    (outside / "victim.txt").write_text("the user's own file")
    return folder, outside


def _check(code, captured, expect, folder, name):
    assert "Traceback" not in captured.err, (name, captured.err)
    assert ANSI not in captured.out + captured.err, name           # escape codes are shown, never obeyed
    if expect == ERROR or (expect == EITHER and code != 0):
        assert code == 2, (name, code, captured.err)
        one_line_error(captured.err)
    else:
        assert code == 0, (name, captured.err)
        page = (folder / "report.html").read_text(encoding="utf-8")
        assert MARK not in page and "<script>1</script>" not in page, name


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_a_tampered_folder_is_one_line_or_an_escaped_success(run, received, name, capsys):
    tiny, _ = run
    folder, outside = received
    change, expect = CASES[name]
    change(folder, outside)
    before = _outside_state(outside)
    code = main(["report", str(folder)])
    _check(code, capsys.readouterr(), expect, folder, name)
    code = main(["resume", str(folder), "--study", str(tiny), "--n-jobs", "1", "--no-progress"])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and ANSI not in captured.out + captured.err, (name, captured.err)
    assert code in (0, 2), (name, code, captured.err)
    if code == 2:
        one_line_error(captured.err)
    else:       # resume rewrites what it was given code for (the record, the replay, the pictures): clean
        assert not any(word in name for word in RESUME_REFUSES), f"{name}: resume accepted it"
        assert MARK not in (folder / "report.html").read_text(encoding="utf-8"), name
    try:                                            # the view's loader: only an InputError
        result_from_archive(load_study(str(tiny)), folder)
    except InputError:
        pass
    assert _outside_state(outside) == before, name
    assert not (outside / "site" / "evil.pth").exists()


def test_the_corpus_holds_sixty_cases_and_every_failure_of_the_issue():
    assert len(CASES) >= 60
    for needed in ("report.html link", "plots link", "lock link", "report.html dangling .pth link",
                   "failure message markup", "event generation markup", "replay legend url", "F NaN",
                   "pop_size 1e8", "study_ref escape codes"):
        assert needed in CASES
