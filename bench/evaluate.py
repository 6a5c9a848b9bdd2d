"""Benchmark: seconds per ``evaluate_design`` of the built-in studies, against an earlier commit.

Run from the repository root:  python -m bench.evaluate [--designs 32] [--studies office maintenance]

For each study (office, maintenance, rrr_layout), ``--designs`` seeded random designs (uniform
in the design space, the same for both sides) are evaluated one after the other in one process
on one core (BLAS and numba threads set to 1), after one warm-up evaluation (JIT, FCL, casadi)
that is not timed. Figures per study: the median seconds per design, the plans evaluated (one
per (person, task) case), the mean accessibility (so a speed-up that comes from giving up shows),
and the share of the timed seconds by phase: the greedy steps, each intervention agent by its
name, the scoring (``ergo.evaluate.score_case``), and the rest (scene and checker builds, plan
set-up, carrying out proposals).

The same measurement runs, in the same run, on ``--baseline`` (default da686ff, the commit before
issue 10's work): it is checked out in a temporary git worktree and measured in a subprocess
whose PYTHONPATH points at it. Both sides run as subprocesses of this script, alternating study
by study, so drift on a shared machine hits both. Prints a table, then exactly one JSON line.
Target: office and maintenance at least 4x faster than the baseline (ratio of medians).
"""

from __future__ import annotations

import os

# One core: BLAS and numba read their thread counts when they are imported, so these come
# before the imports below (ruff's E402 allows os.environ changes between imports).
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["MKL_NUM_THREADS"] = "1"
os.environ["NUMBA_NUM_THREADS"] = "1"

import argparse
import functools
import importlib
import inspect
import json
import pkgutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ("office", "maintenance", "rrr_layout")
BASELINE = "da686ffc92f8c338b0c38f4301baea430ce697de"
TARGET_SPEEDUP = 4.0
TARGET_STUDIES = ("office", "maintenance")


# ---------------------------------------------------------------- the measurement (one side)
class Phases:
    """Wall time by phase, gathered by wrapping the planner's greedy step, every agent's
    ``propose`` and the scoring; works on any commit that has those names."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def wrap(self, owner: object, attr: str, label: object) -> None:
        inner = getattr(owner, attr)

        @functools.wraps(inner)
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                name = label(args) if callable(label) else label
                self.seconds[name] += time.perf_counter() - t0

        setattr(owner, attr, timed)

    def install(self) -> None:
        import kinematics.planning as planning
        import moo.study
        from kinematics.planning import soo

        self.wrap(soo._Search, "greedy", "greedy steps")
        self.wrap(moo.study, "score_case", "scoring")
        seen = set()
        modules = [planning] + [importlib.import_module(f"kinematics.planning.{m.name}")
                                for m in pkgutil.iter_modules(planning.__path__)]
        for module in modules:
            for cls in vars(module).values():
                if (inspect.isclass(cls) and cls not in seen and isinstance(getattr(cls, "name", None), str)
                        and callable(getattr(cls, "propose", None))):
                    seen.add(cls)
                    self.wrap(cls, "propose", lambda args: f"agent {args[0].name}")


def measure_here(studies: list[str], designs: int, seed: int) -> dict:
    """Evaluate each study's designs in this process; the figures as a dict."""
    from moo.study import evaluate_design

    phases = Phases()
    phases.install()
    out = {}
    for name in studies:
        study = importlib.import_module(f"studies.{name}").STUDY
        space = study.space
        X = space.xl + np.random.default_rng(seed).random((designs, len(space))) * (space.xu - space.xl)
        evaluate_design(study, X[0], seed)                # warm-up: JIT, FCL, casadi; not timed
        phases.seconds.clear()
        times, plans, access = [], 0, []
        for x in X:
            t0 = time.perf_counter()
            result = evaluate_design(study, x, seed)
            times.append(time.perf_counter() - t0)
            plans += len(result.evaluation.cases)
            access.append(result.evaluation.accessibility)
        total = sum(times)
        shares = {k: v / total for k, v in sorted(phases.seconds.items(), key=lambda kv: -kv[1])}
        shares["rest"] = 1.0 - sum(shares.values())
        out[name] = {"median_s": statistics.median(times), "plans": plans,
                     "accessibility": float(np.mean(access)), "phases": shares}
    return out


# ---------------------------------------------------------------- the two sides
def run_side(path: Path, studies: list[str], designs: int, seed: int) -> dict:
    """This script's measurement in a subprocess importing the code at ``path``."""
    env = dict(os.environ, PYTHONPATH=str(path))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--designs", str(designs),
           "--seed", str(seed), "--studies", *studies]
    done = subprocess.run(cmd, cwd=path, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"measuring {path} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--designs", type=int, default=32, help="random designs per study")
    parser.add_argument("--studies", nargs="+", default=list(STUDIES), choices=STUDIES)
    parser.add_argument("--seed", type=int, default=1, help="seed of the designs and of the evaluations")
    parser.add_argument("--baseline", default=BASELINE, help="the commit to compare with")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.designs < 1:
        parser.error("--designs must be >= 1")
    if args.worker:
        print(json.dumps(measure_here(args.studies, args.designs, args.seed)))
        return

    with tempfile.TemporaryDirectory(prefix="cedo-baseline-") as tmp:
        base = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(base), args.baseline],
                       check=True)
        try:
            now, then = {}, {}
            for name in args.studies:                     # alternating, so drift hits both
                then.update(run_side(base, [name], args.designs, args.seed))
                now.update(run_side(ROOT, [name], args.designs, args.seed))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)

    out: dict = {"designs": args.designs, "seed": args.seed, "baseline": args.baseline[:10]}
    print(f"{'study':>12} {'plans':>6} {'median [s]':>11} {'baseline [s]':>13} {'speed-up':>9} "
          f"{'access.':>8} {'base access.':>13}")
    for name in args.studies:
        a, b = now[name], then[name]
        ratio = b["median_s"] / a["median_s"]
        print(f"{name:>12} {a['plans']:6d} {a['median_s']:11.3f} {b['median_s']:13.3f} {ratio:9.2f} "
              f"{a['accessibility']:8.2f} {b['accessibility']:13.2f}")
        for side, r in (("now", a), ("baseline", b)):
            print(f"{'':>12} {side:>8}: " + ", ".join(f"{k} {v:.0%}" for k, v in r["phases"].items()))
        out[name] = {"median_s": round(a["median_s"], 4), "baseline_median_s": round(b["median_s"], 4),
                     "speedup": round(ratio, 2), "plans": a["plans"], "baseline_plans": b["plans"],
                     "accessibility": round(a["accessibility"], 3),
                     "baseline_accessibility": round(b["accessibility"], 3),
                     "phases": {k: round(v, 3) for k, v in a["phases"].items()},
                     "baseline_phases": {k: round(v, 3) for k, v in b["phases"].items()}}
    print(f"median seconds per evaluate_design over {args.designs} seeded random designs per study, one core, "
          f"measured side by side with {args.baseline[:10]}; phases: share of the timed seconds.")
    met = [out[s]["speedup"] >= TARGET_SPEEDUP for s in TARGET_STUDIES if s in out]
    ok = bool(met) and all(met)
    print(f"target: {', '.join(TARGET_STUDIES)} >= {TARGET_SPEEDUP:g}x: " + ("met" if ok else "NOT MET"))
    out["targets_met"] = ok
    print(json.dumps(out))


if __name__ == "__main__":
    main()
