"""Recording the compile plan of a first run (``kinematics.compiled``): which of cedo's kernels an
evaluation calls, with which type signatures, in the order it first calls them.

Run from the repository root after a change to a kernel's arguments:
    python -m moo.search.compile_plan

It evaluates the centre design of the main job and of the maintenance bay (seed 1) in a fresh
interpreter with an empty numba cache, so that every kernel compiles and numba's compile events
give the order, and writes ``kinematics/compiled_kernels.json``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from kinematics.compiled import PACKAGES, PLAN, encode_type

from ..study import evaluate_design
from .loader import resolve_study

RECORDED_STUDIES = ("workstation", "maintenance")


def observed_signatures(studies: tuple[str, ...] = RECORDED_STUDIES) -> list[tuple[str, list]]:
    """Evaluate the centre design of each study (seed 1) in this process; every cedo kernel
    signature that compiled meanwhile, in the order the compiles began (with an empty cache,
    the order the evaluation first calls them; with a warm one, nothing compiles)."""
    from numba.core import event

    seen: dict[tuple, None] = {}

    class Recorder(event.Listener):
        def on_start(self, e) -> None:
            d = e.data["dispatcher"]
            if d.py_func.__module__.split(".")[0] in PACKAGES:
                sig = json.dumps([encode_type(t) for t in e.data["args"]])
                seen.setdefault((f"{d.py_func.__module__}.{d.py_func.__name__}", sig), None)

        def on_end(self, e) -> None:
            pass

    recorder = Recorder()
    event.register("numba:compile", recorder)
    try:
        for reference in studies:
            study, _ = resolve_study(reference)
            evaluate_design(study, study.space.centre(), seed=1)
    finally:
        event.unregister("numba:compile", recorder)
    return [(name, json.loads(sig)) for name, sig in seen]


def plan_text(body: dict) -> str:
    """The plan as JSON, one kernel a line (a change to one kernel is one line of a diff)."""
    lines = [json.dumps(entry) for entry in body["kernels"]]
    return ('{"about": ' + json.dumps(body["about"]) + ',\n "kernels": [\n  '
            + ",\n  ".join(lines) + "\n ]\n}\n")


def record(path: Path = PLAN) -> int:
    """Write the plan from an evaluation with an empty numba cache (a subprocess of its own);
    returns how many kernel signatures it holds."""
    with tempfile.TemporaryDirectory(prefix="cedo-record-") as cache:
        code = "import json; from moo.search.compile_plan import observed_signatures as o; print(json.dumps(o()))"
        done = subprocess.run([sys.executable, "-c", code], env={**os.environ, "NUMBA_CACHE_DIR": cache},
                              capture_output=True, text=True, check=True)
    entries = json.loads(done.stdout.strip().splitlines()[-1])
    body = {"about": "cedo's kernels in the order an evaluation first calls them, with their type signatures "
                     "(kinematics.compiled; written by python -m moo.search.compile_plan)",
            "kernels": [{"kernel": name, "signature": sig} for name, sig in entries]}
    path.write_text(plan_text(body))
    return len(entries)


if __name__ == "__main__":
    print(f"{record()} kernel signatures written to {PLAN}")
