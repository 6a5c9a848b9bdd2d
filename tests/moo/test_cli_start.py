"""The command line starts light: parsing ``--help`` and listing the studies load none of the
heavy libraries (numba, trimesh, FCL, casadi, pymoo, dask, ...) nor any study, whatever the
machine's speed; each command's module is named, and imported, only when it runs; ``cedo list``
reads the studies' descriptions from their source and agrees with the studies themselves."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import moo.cli
from moo.cli import build_parser, command_list
from moo.search.loader import builtin_studies
from moo.search.registry import builtin_references, source_description

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numba", "trimesh", "fcl", "casadi", "pymoo", "dask", "distributed", "scipy", "matplotlib", "viser",
         "joblib", "studies")

LOADED = """
import json, sys
from moo.cli import main
for argv in {argvs!r}:
    try:
        main(argv)
    except SystemExit:
        pass
print(json.dumps(sorted({{name.split(".")[0] for name in sys.modules}})))
"""


def _commands() -> dict:
    """{name: subparser} of the ``cedo`` parser."""
    return build_parser()._subparsers._group_actions[0].choices


def _loaded_after(*argvs: list[str]) -> set[str]:
    done = subprocess.run([sys.executable, "-c", LOADED.format(argvs=list(argvs))], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stdout.strip().splitlines()[-1]))


def test_help_and_list_load_no_heavy_library():
    loaded = _loaded_after(["--help"], *[[c, "--help"] for c in _commands()], ["list"], ["frobnicate"])
    assert "moo" in loaded and "numpy" in loaded        # the parser was built (numpy: kinematics.errors)
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_running_a_command_imports_its_module():
    loaded = _loaded_after(["show", "--out", "/dev/null/x"])     # fails at once: not a folder
    assert {"numba", "trimesh"} <= loaded, "the show command never loaded the models"


def test_every_command_names_a_function_that_exists():
    subparsers = _commands()
    assert set(subparsers) == {"run", "resume", "report", "list", "plan", "view", "design", "show"}
    for name, sub in subparsers.items():
        func = sub.get_default("func")
        target = func.load() if hasattr(func, "load") else func
        assert callable(target), name


def test_list_says_what_the_studies_say():
    studies = builtin_studies()
    for name, ref in builtin_references().items():
        assert source_description(ref) == studies[name].description, name


@pytest.mark.parametrize("body, expected", [
    ('STUDY = Study(name="a", description="From the call")', "From the call"),
    ('STUDY = moo.study.Study(name="a", description="Qualified")', "Qualified"),
    ('STUDY = Study(name="a")', "The module's docstring."),
    ('STUDY = Study(name="a", description="first")\nSTUDY = Study(name="a", description="last")', "last"),
    ('STUDY = Study(name="a", description=f"{1}")', None),             # not a literal: the study is loaded
    ('STUDY = Study(**FIELDS)', None),
    ('STUDY = make_study()', None),
    ('OTHER = Study(name="a", description="x")', None),
])
def test_a_description_is_read_from_the_source_or_not_at_all(tmp_path, monkeypatch, body, expected):
    (tmp_path / "cedo_probe_study.py").write_text(f'"""The module\'s docstring."""\n\n{textwrap.dedent(body)}\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert source_description("cedo_probe_study:STUDY") == expected
    assert "cedo_probe_study" not in sys.modules            # read, never run


def test_a_missing_module_has_no_description():
    assert source_description("cedo_no_such_module_here:STUDY") is None


def test_list_loads_a_study_whose_source_does_not_say(tmp_path, monkeypatch, capsys):
    (tmp_path / "cedo_probe_computed.py").write_text(
        "import dataclasses\nfrom tests.moo.small_study import STUDY as _SMALL\n\n"
        "STUDY = dataclasses.replace(_SMALL, description='computed ' + 'here')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(moo.cli, "builtin_references", lambda: {"probe": "cedo_probe_computed:STUDY"})
    assert command_list(None) == 0
    assert capsys.readouterr().out == "probe  computed here\n"
