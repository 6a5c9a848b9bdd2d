"""The compile plan of a first run (``kinematics.compiled``): the kernels and type signatures that
a second worker compiles while the first evaluates the first design. The plan must be what an
evaluation really calls (else that worker compiles in vain, and the first design compiles alone
again), and compiling it must fill numba's cache for the evaluating process to load."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kinematics import compiled

ROOT = Path(__file__).resolve().parents[2]

# In a fresh interpreter: evaluate each recorded study's centre design, then list every cedo
# kernel's signatures (compiled here or loaded from the cache) in the plan's JSON form.
_OBSERVE = """
import gc, json
from numba.core.registry import CPUDispatcher
from kinematics.compiled import PACKAGES, encode_type
from moo.search.compile_plan import RECORDED_STUDIES
from moo.search.loader import resolve_study
from moo.study import evaluate_design
for reference in RECORDED_STUDIES:
    study, _ = resolve_study(reference)
    evaluate_design(study, study.space.centre(), seed=1)
seen = []
for d in gc.get_objects():
    if isinstance(d, CPUDispatcher) and d.py_func.__module__.split(".")[0] in PACKAGES:
        name = d.py_func.__module__ + "." + d.py_func.__name__
        seen += [[name, [encode_type(t) for t in sig]] for sig in d.signatures]
print(json.dumps(seen))
"""


def _python(code: str, **env: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**os.environ, **env},
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1]


def _key(name: str, signature: list) -> tuple[str, str]:
    return name, json.dumps(signature, sort_keys=True)


def test_the_plan_is_what_an_evaluation_calls():
    plan = {_key(name, sig) for name, sig in compiled.planned()}
    observed = {_key(name, sig) for name, sig in json.loads(_python(_OBSERVE))}
    assert plan, "kinematics/compiled_kernels.json is missing or empty"
    # (the kernels that only other kernels call are compiled into them: with a warm cache they are
    # loaded with their caller, and only a cold evaluation, as the recording runs, lists them)
    assert observed - plan == set(), ("kernels an evaluation calls are not in the plan: run "
                                      "python -m moo.search.compile_plan")
    for name, _ in plan:
        assert hasattr(compiled._dispatcher(name), "compile"), name


def test_every_planned_signature_is_rebuilt_exactly():
    from numba.core import types

    for name, signature in compiled.planned():
        rebuilt = [compiled.decode_type(t) for t in signature]
        assert all(isinstance(t, types.Type) for t in rebuilt), name
        assert [compiled.encode_type(t) for t in rebuilt] == signature, name


def test_an_unknown_type_has_no_json_form():
    from numba.core import types

    with pytest.raises(TypeError, match="no JSON form"):
        compiled.encode_type(types.unicode_type)


def test_compiling_the_plan_fills_an_empty_cache_for_the_next_process(tmp_path):
    entry = next(e for e in compiled.planned() if e[0] == "ergo.visual_field.rays_to")
    compile_it = ("import json; from kinematics.compiled import compile_planned; "
                  f"print(compile_planned(entries=[tuple(json.loads({json.dumps(entry)!r}))]))")
    assert _python(compile_it, NUMBA_CACHE_DIR=str(tmp_path)) == "1"
    assert list(tmp_path.rglob("*rays_to*.nbc")), "nothing written to the cache"
    load_it = ("import numpy as np; from ergo.visual_field import rays_to; "
               "rays_to(np.zeros((2, 3)), np.ones((4, 3))); s = rays_to.stats; "
               "print(sum(s.cache_hits.values()), sum(s.cache_misses.values()))")
    assert _python(load_it, NUMBA_CACHE_DIR=str(tmp_path)) == "1 0"     # loaded, not compiled


def test_a_stale_entry_is_skipped():
    stale = [("kinematics.compiled.no_such_kernel", ["float64"]), ("ergo.visual_field.rays_to", [{"tuple": "x:y"}])]
    assert compiled.compile_planned(entries=stale) == 0
