"""Archive integrity: an archive is checked (SQLite's quick_check, the schema, its format) before
anything is written, and a damaged one is never written to: the message names the damage and
says what can still be read."""

import hashlib
import json
import shutil
import sqlite3

import pytest

from kinematics.errors import InputError
from moo.cli import main
from moo.search.archive import ARCHIVE, FORMAT, Archive, read_snapshot
from tests.moo.trust_files import one_line_error, quick_run


@pytest.fixture(scope="module")
def sound(tmp_path_factory):
    root = tmp_path_factory.mktemp("integrity")
    tiny, out = quick_run(root)
    n = len(read_snapshot(out / ARCHIVE).evaluations)
    return tiny, out, n


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _garbage(path):
    data = bytearray(path.read_bytes())
    data[:100] = bytes(range(100, 200))          # the header: no longer an SQLite file
    path.write_bytes(bytes(data))


def _garbage_pages(path):
    data = bytearray(path.read_bytes())
    page = 4096
    for start in range(2 * page, len(data), 2 * page):     # every other page after the first two
        data[start + 16:start + 400] = b"\xa5" * 384
    path.write_bytes(bytes(data))


def _sql(statement):
    def damage(path):
        with sqlite3.connect(path) as db:
            db.executescript(statement)
        db.close()
    return damage


DAMAGE = {
    "truncated": (_truncate, ["is damaged"]),
    "garbage_header": (_garbage, ["is damaged", "SQLite cannot", "No evaluation can be read"]),
    "garbage_pages": (_garbage_pages, ["is damaged"]),
    "missing_table": (_sql("DROP TABLE generations"), ["is damaged", "table 'generations' is missing",
                                                       "evaluations can still be read"]),
    "missing_column": (_sql("ALTER TABLE evaluations DROP COLUMN breakdown"),
                       ["table 'evaluations' lacks the columns breakdown"]),
    "wrong_version": (_sql(f"UPDATE meta SET value = '{json.dumps('cedo-archive/99')}' WHERE key = 'format'"),
                      ["not an archive cedo can use", "'cedo-archive/99'", FORMAT, "evaluations can still be read"]),
    "no_version": (_sql("DELETE FROM meta WHERE key = 'format'"), ["not an archive cedo can use", "records no format",
                                                                   FORMAT]),
    # An archive of an earlier cedo: no format, and none of the tables added since. Not damage.
    "earlier_cedo": (_sql("DELETE FROM meta WHERE key = 'format'; DROP TABLE failures; DROP TABLE events"),
                     ["not an archive cedo can use", "written by cedo before", FORMAT]),
}


def _digest(folder):
    """The archive's bytes, and its WAL's (a read-only reader may leave an empty WAL and the
    shared-memory index beside it: coordination files, not data)."""
    wal = folder / (ARCHIVE + "-wal")
    return (hashlib.sha256((folder / ARCHIVE).read_bytes()).hexdigest(),
            wal.read_bytes() if wal.exists() else b"")


@pytest.mark.parametrize("kind", sorted(DAMAGE))
def test_a_damaged_archive_is_never_written_to(sound, tmp_path, capsys, kind):
    tiny, out, n = sound
    folder = tmp_path / "damaged"
    shutil.copytree(out, folder)
    damage, needles = DAMAGE[kind]
    damage(folder / ARCHIVE)
    before = _digest(folder)
    if kind in ("missing_table", "wrong_version"):
        needles = [f"{n} of its evaluations" if "still be read" in s else s for s in needles]
    assert main(["resume", str(folder), "--study", str(tiny), "--n-jobs", "1", "--no-progress"]) == 2
    line = one_line_error(capsys.readouterr().err, str(folder / ARCHIVE), *needles)
    assert "another --out" in line
    assert main(["run", str(tiny), "--quick", "--out", str(folder), "--n-jobs", "1", "--no-progress"]) == 2
    one_line_error(capsys.readouterr().err, "cedo wrote nothing", *needles)
    with pytest.raises(InputError, match="cedo wrote nothing"):
        Archive(folder / ARCHIVE)
    assert _digest(folder) == before                       # not one byte written


def test_a_fresh_archive_records_its_format_and_a_sound_one_opens(tmp_path):
    with Archive(tmp_path / ARCHIVE) as archive:
        assert archive.meta() == {"format": FORMAT}
        archive.set_meta(seed=2)
    with Archive(tmp_path / ARCHIVE) as archive:
        assert archive.meta() == {"format": FORMAT, "seed": 2}
