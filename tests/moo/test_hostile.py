"""The failures of issue 26 one by one: writes stay in the folder, every string is data,
``--out`` only for cedo's folders, bounded work, one line for bad input; and hypothesis-made
archives, study.json and replay files fed to the readers give only an InputError, never a hang."""

import json
import os
import sqlite3
import urllib.request
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinematics.errors import InputError
from moo.cli import main
from moo.folder import UnsafePath, check_out, open_lock, write_file
from moo.report.incidents import incidents_html
from moo.report.replay3d import check_replay, read_replay
from moo.search.archive import ARCHIVE, FORMAT, SCHEMA
from moo.search.faults import read_incidents
from moo.search.indicators import hypervolume
from moo.search.problem import capped_n_jobs, cpu_count
from moo.search.results import result_from_archive
from moo.search.schema import read_study_json
from moo.text import css_colour, markdown_text, terminal_text
from tests.fuzzing import FUZZ, time_limit
from tests.moo import small_study
from tests.moo.trust_files import cli, one_line_error, study_file


# --------------------------------------------------------------------------- 1. writes stay in the folder
def test_a_write_never_follows_a_link(tmp_path):
    outside = tmp_path / "victim"
    outside.write_text("mine")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "report.html").symlink_to(outside)
    with pytest.raises(UnsafePath, match="report.html.*symbolic link"):
        write_file(folder, "report.html", "<html>")
    (folder / "plots").symlink_to(tmp_path)
    with pytest.raises(UnsafePath, match="plots.*symbolic link"):
        write_file(folder, "plots/objectives.png", b"png")
    assert outside.read_text() == "mine" and not (tmp_path / "objectives.png").exists()
    write_file(folder, "front.csv", "a,b\n")                    # a temporary file renamed into place
    assert (folder / "front.csv").read_text() == "a,b\n"
    assert sorted(p.name for p in folder.iterdir()) == ["front.csv", "plots", "report.html"]


def test_the_lock_file_is_never_a_link(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("not to be truncated")
    (tmp_path / ".cedo.lock").symlink_to(victim)
    with pytest.raises(UnsafePath):
        open_lock(tmp_path / ".cedo.lock")
    assert victim.read_text() == "not to be truncated"


# --------------------------------------------------------------------------- 2. every string is data
def test_one_helper_per_context():
    assert css_colour("#ABC") == "#aabbcc" and css_colour("rgb(1, 2, 255)") == "#0102ff"
    for bad in ("url(https://example.com)", "red", "#12345g", "rgb(1,2,300)", "#fff;background:url(x)", None, 3):
        with pytest.raises(InputError):
            css_colour(bad)
    md = markdown_text('<iframe srcdoc="<script>x</script>">|[a](javascript:1)')
    assert "<" not in md and "\\|" in md and "\\[" in md
    assert terminal_text("a\x1b]52;c;x\x07b\r") == "a\\x1b]52;c;x\\x07b\\x0d"


def test_the_incidents_section_escapes_every_field(tmp_path):
    mark = "<img src=x onerror=alert(1)>"
    (tmp_path / ARCHIVE).touch()
    with sqlite3.connect(tmp_path / ARCHIVE) as db:
        db.executescript(SCHEMA)
        db.execute("INSERT INTO meta VALUES ('format', ?)", (json.dumps(FORMAT),))
        db.execute("INSERT INTO failures VALUES ('k', 1, '[0.1]', ?, ?, 'tb', 0.5, 1.0)",
                   (json.dumps({"a": mark}), mark))
        db.execute("INSERT INTO events (created, generation, kind, detail, n_designs) VALUES (1, 2, ?, ?, 3)",
                   (mark, mark))
    db.close()
    page = incidents_html(tmp_path)
    assert mark not in page and "&lt;img" in page
    with sqlite3.connect(tmp_path / ARCHIVE) as db:     # markup in an INTEGER column: refused
        db.execute("UPDATE events SET generation = ?", (mark,))
    db.close()
    with pytest.raises(InputError, match="generation"):
        read_incidents(tmp_path)


def test_study_ref_escape_codes_are_shown_not_obeyed(tmp_path):
    tiny = study_file(tmp_path)
    out = tmp_path / "run"
    assert main(["run", str(tiny), "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    with sqlite3.connect(out / ARCHIVE) as db:
        config = json.loads(db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()[0])
        config["study_ref"] = "evil\x1b]52;c;cGF5bG9hZA==\x07\x1b[2J:STUDY"
        db.execute("UPDATE meta SET value = ? WHERE key = 'config'", (json.dumps(config),))
    db.close()
    proc = cli("resume", str(out), "--n-jobs", "1")
    assert proc.returncode == 2
    line = one_line_error(proc.stderr, "needs the study's code")
    assert "\x1b" not in line and "\\x1b]52" in line


# --------------------------------------------------------------------------- 3. the viewer
@pytest.fixture(scope="module")
def viewer(tmp_path_factory):
    pytest.importorskip("viser")
    from moo.view import Viewer

    out = tmp_path_factory.mktemp("guard") / "run"
    assert main(["run", "tests.moo.small_study:STUDY", "--quick", "--out", str(out), "--n-jobs", "1",
                 "--no-progress"]) == 0
    v = Viewer(out, small_study.STUDY)
    v.start()
    yield v
    v.stop()


def _handshake(port, *, path="/", origin=None, cookie=None):
    import viser
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    headers = {}
    if origin:
        headers["Origin"] = origin
    if cookie:
        headers["Cookie"] = cookie
    kwargs = {"additional_headers": headers, "subprotocols": [f"viser-v{viser.__version__}"], "open_timeout": 10}
    try:
        with connect(f"ws://127.0.0.1:{port}{path}", **kwargs):
            return 101
    except InvalidStatus as exc:
        return exc.response.status_code


def test_the_viewer_takes_only_same_origin_websockets_with_the_token(viewer):
    port, token = viewer.server.get_port(), viewer.token
    good = f"/?cedo_token={token}"
    assert _handshake(port, path=good, origin=f"http://127.0.0.1:{port}") == 101
    assert _handshake(port, origin=f"http://127.0.0.1:{port}", cookie=f"cedo_token_{port}={token}") == 101
    assert _handshake(port, path=good, origin="http://evil.example") == 403
    assert _handshake(port, path=good, origin=f"http://127.0.0.1:{port + 1}") == 403
    assert _handshake(port, origin=f"http://127.0.0.1:{port}") == 403                 # no token
    assert _handshake(port, path="/?cedo_token=guess", origin=f"http://127.0.0.1:{port}") == 403
    from moo.view.guard import refusal

    assert refusal({"Host": f"evil.example:{port}"}, "/", port, token) is not None        # DNS rebinding
    assert refusal({"Host": f"localhost:{port}"}, "/", port, token) is None
    with urllib.request.urlopen(viewer.url, timeout=10) as page:                  # the page sets the cookie
        assert f"cedo_token_{port}={token}" in page.headers["Set-Cookie"]


def test_the_front_table_is_text(viewer):
    name = small_study.STUDY.space.names[0]
    viewer.result.designs[viewer.front[0]][name] = '<iframe srcdoc="<script>parent.x=1</script>">'
    table = viewer.front_markdown()
    assert "<iframe" not in table and "&lt;iframe" in table


def test_a_taken_port_is_an_error_unless_port_0(viewer):
    from moo.view.stage import Stage

    taken = viewer.server.get_port()
    stage = Stage(small_study.STUDY)
    with pytest.raises(InputError, match="is taken"):
        stage._open_server(taken, "x")
    stage._open_server(0, "any")
    try:
        assert stage.server.get_port() != taken
    finally:
        stage.stop()


# --------------------------------------------------------------------------- 4. --out
@pytest.mark.parametrize("where", ["root", "home", "proc", "user folder", "a file in the path"])
def test_out_is_only_a_new_folder_or_one_of_cedos(tmp_path, monkeypatch, capsys, where):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "study.json").write_text("the user's own")
    (tmp_path / "file").write_text("x")
    out = {"root": "/", "home": str(home), "proc": "/proc/self", "user folder": str(mine),
           "a file in the path": str(tmp_path / "file" / "sub")}[where]
    assert main(["run", "tests.moo.small_study:STUDY", "--quick", "--out", out, "--n-jobs", "1",
                 "--no-progress"]) == 2
    one_line_error(capsys.readouterr().err)
    assert (mine / "study.json").read_text() == "the user's own" and list(home.iterdir()) == []


def test_out_accepts_a_new_folder_and_one_with_an_archive(tmp_path):
    check_out(tmp_path / "new")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / ARCHIVE).touch()
    check_out(tmp_path / "run")
    with pytest.raises(InputError, match="cedo did not make"):
        (tmp_path / "other").mkdir()
        (tmp_path / "other" / "notes.txt").touch()
        check_out(tmp_path / "other")


# --------------------------------------------------------------------------- 5. bounded work
def test_nan_objectives_do_not_hang_the_hypervolume():
    import numpy as np

    with time_limit(10), pytest.raises(InputError, match="not finite"):
        hypervolume(small_study.STUDY, np.array([[np.nan, 0.5, 0.5, 0.5][:len(small_study.STUDY.objectives)]]))


def test_n_jobs_is_capped_at_the_cpu_count(capsys):
    assert capped_n_jobs(cpu_count() + 38, "loky") == cpu_count()
    assert "warning: --n-jobs" in capsys.readouterr().err
    assert capped_n_jobs(1, "loky") == 1 and capped_n_jobs(40, "dask") == 40


def test_a_study_that_exits_while_loading_is_an_error(tmp_path):
    path = tmp_path / "exits.py"
    path.write_text("import sys\nsys.exit(0)\n")
    proc = cli("run", str(path), "--quick", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    one_line_error(proc.stderr, "sys.exit(0)")


def test_a_scheduler_that_is_not_an_address_is_one_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    assert main(["run", "tests.moo.small_study:STUDY", "--quick", "--backend", "dask", "--scheduler", "notaurl",
                 "--out", str(tmp_path / "out")]) == 2
    one_line_error(capsys.readouterr().err, "scheduler")


def test_an_os_error_on_out_is_one_line(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        if os.access(folder, os.W_OK):
            pytest.skip("running as a user who may write anywhere")
        assert main(["run", "tests.moo.small_study:STUDY", "--quick", "--out", str(folder / "run"),
                     "--no-progress"]) == 2
        one_line_error(capsys.readouterr().err)
    finally:
        folder.chmod(0o700)


# --------------------------------------------------------------------------- hypothesis: the readers
_scalar = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=True),
                    st.text(max_size=20))
_json = st.recursive(_scalar, lambda inner: st.lists(inner, max_size=4)
                     | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=20)
_cell = st.one_of(_scalar, _json.map(json.dumps), st.binary(max_size=10))


def _write_archive(folder: Path, rows, meta, events, failures) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    with sqlite3.connect(folder / ARCHIVE) as db:
        db.executescript(SCHEMA)
        db.execute("INSERT OR REPLACE INTO meta VALUES ('format', ?)", (json.dumps(FORMAT),))
        for k, v in meta.items():
            db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (k, v))
        for i, r in enumerate(rows):
            db.execute("INSERT INTO evaluations (x_key, generation, x, design, objectives, F, G, breakdown, seconds, "
                       "created) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0)", (f"k{i}", *r))
        for e in events:
            db.execute("INSERT INTO events (created, generation, kind, detail, n_designs) VALUES (?, ?, ?, ?, ?)", e)
        for i, f in enumerate(failures):
            db.execute("INSERT INTO failures VALUES (?, ?, ?, ?, ?, ?, ?, 0)", (f"f{i}", *f))
    db.close()


@pytest.fixture(scope="module")
def good_record(tmp_path_factory):
    from moo.summary import study_record

    return json.dumps(study_record(small_study.STUDY, "tests.moo.small_study:STUDY"))


@FUZZ
@given(data=st.data())
def test_fuzzed_archives_give_only_an_input_error(tmp_path_factory, good_record, data):
    folder = tmp_path_factory.mktemp("fuzz") / "run"
    n_var, n_obj = len(small_study.STUDY.space.names), len(small_study.STUDY.objectives)
    good_row = st.tuples(st.just(1), st.just(json.dumps([0.1] * n_var)),
                         st.just(json.dumps(dict.fromkeys(small_study.STUDY.space.names, 0.1))),
                         st.just("{}"), st.just(json.dumps([0.5] * n_obj)), st.just("[]"), st.just("[]"),
                         st.just(0.1))
    row = st.one_of(good_row, st.tuples(*[_cell] * 8))
    rows = data.draw(st.lists(row, min_size=0, max_size=4))
    meta = data.draw(st.dictionaries(st.sampled_from(["seed", "config", "study_record", "definition", "x"]),
                                     st.one_of(_cell.filter(lambda c: isinstance(c, str)), st.just(good_record)),
                                     max_size=4))
    events = data.draw(st.lists(st.tuples(*[_cell] * 5), max_size=3))
    failures = data.draw(st.lists(st.tuples(*[_cell] * 6), max_size=3))
    try:
        _write_archive(folder, rows, meta, events, failures)
    except (sqlite3.Error, OverflowError):
        return                                          # SQLite would not store it: not a folder anyone has
    for reader in (lambda: result_from_archive(None, folder), lambda: result_from_archive(small_study.STUDY, folder),
                   lambda: read_incidents(folder), lambda: incidents_html(folder)):
        with time_limit(20):
            try:
                reader()
            except InputError:
                pass


@FUZZ
@given(doc=_json)
def test_fuzzed_study_json_gives_only_an_input_error(tmp_path_factory, doc):
    folder = tmp_path_factory.mktemp("fuzzjson")
    (folder / "study.json").write_text(json.dumps(doc))
    with time_limit(5):
        try:
            read_study_json(folder)
        except InputError:
            pass


@pytest.fixture(scope="module")
def a_replay(tmp_path_factory):
    from moo.report.replay3d import replay_payload
    from moo.study import plan_design

    scene, cases = plan_design(small_study.STUDY, small_study.STUDY.space.centre(), 1)
    return replay_payload(scene, cases, title="t")


@FUZZ
@given(data=st.data())
def test_fuzzed_replay_files_give_only_an_input_error(tmp_path_factory, a_replay, data):
    payload = json.loads(json.dumps(a_replay))
    for _ in range(data.draw(st.integers(1, 3))):         # replace a few values, anywhere in the tree
        node, path = payload, []
        while isinstance(node, (dict, list)) and node and data.draw(st.booleans()):
            key = data.draw(st.sampled_from(list(node) if isinstance(node, dict) else list(range(len(node)))))
            path.append((node, key))
            node = node[key]
        if path:
            parent, key = path[-1]
            parent[key] = data.draw(_json)
    folder = tmp_path_factory.mktemp("fuzzreplay")
    (folder / "replay_knee.json").write_text(json.dumps(payload))
    with time_limit(10):
        try:
            read_replay(folder / "replay_knee.json")
        except InputError:
            pass


def test_the_replay_the_report_writes_passes_its_own_check(a_replay):
    assert check_replay(json.loads(json.dumps(a_replay)))["format"] == a_replay["format"]
