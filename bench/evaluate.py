"""Benchmark: seconds per ``evaluate_design`` of the built-in studies, against an earlier commit.

Run from the repository root:  python -m bench.evaluate [--designs 32] [--studies office maintenance]
                               [--baseline COMMIT]

For each study (office, maintenance, rrr_layout; workstation on request), ``--designs`` seeded random designs (uniform
in the design space, the same for both sides) are evaluated one after the other in one process
on one core (BLAS and numba threads set to 1), after one warm-up evaluation (JIT, FCL, casadi)
that is not timed. Figures per study: the median seconds per design, the plans evaluated (one
per (person, task) case), the mean accessibility (so a speed-up that comes from giving up shows),
the cases that ended ``invalid_start`` and those whose start was moved out of a collision,
and the share of the timed seconds by phase: the greedy steps, each intervention agent by its
name, the scoring (``ergo.evaluate.score_case``), and the rest (scene and checker builds, plan
set-up, carrying out proposals).

The same measurement runs, in the same run, on ``--baseline`` (default da686ff, the commit before
issue 10's work): it is checked out in a temporary git worktree and measured in a subprocess
whose PYTHONPATH points at it. Both sides are worker subprocesses of this script, asked for one
design at a time in alternating order, so drift on a shared machine hits both. "speed-up" is the
ratio of the medians, "paired" the median of the per-design ratios. Prints a table, then exactly
one JSON line. Target: office and maintenance at least 4x faster than the baseline (ratio of
medians).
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
CHOICES = STUDIES + ("workstation",)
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

        for name in ("greedy", "descend", "handover"):       # the later ones: compiled runs of steps
            if hasattr(soo._Search, name):
                self.wrap(soo._Search, name, "greedy steps")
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


class Worker:
    """Evaluates one design at a time on request: the measurement of one side."""

    def __init__(self, seed: int, designs: int) -> None:
        from moo.study import evaluate_design

        self.evaluate, self.seed, self.designs = evaluate_design, seed, designs
        self.phases = Phases()
        self.phases.install()
        self.studies: dict = {}

    def design(self, name: str, i: int) -> dict:
        if name not in self.studies:
            study = importlib.import_module(f"studies.{name}").STUDY
            space = study.space
            X = space.xl + np.random.default_rng(self.seed).random((self.designs, len(space))) * (space.xu - space.xl)
            self.evaluate(study, X[0], self.seed)          # warm-up: JIT, FCL, casadi; not timed
            self.studies[name] = (study, X)
        study, X = self.studies[name]
        self.phases.seconds.clear()
        t0 = time.perf_counter()
        result = self.evaluate(study, X[i], self.seed)
        seconds = time.perf_counter() - t0
        cases = result.evaluation.cases
        return {"seconds": seconds, "plans": len(cases),
                "accessibility": float(result.evaluation.accessibility), "phases": dict(self.phases.seconds),
                "invalid_start": sum(c.status == "invalid_start" for c in cases),
                # an older commit has no start_moved_deg: no start was ever moved there
                "start_moved": sum(getattr(c, "start_moved_deg", None) is not None for c in cases)}

    def serve(self) -> None:
        """Answer "study index" lines on stdin with one JSON line each."""
        for line in sys.stdin:
            name, i = line.split()
            print(json.dumps(self.design(name, int(i))), flush=True)


class Side:
    """A worker subprocess importing the code at ``path``."""

    def __init__(self, path: Path, designs: int, seed: int) -> None:
        env = dict(os.environ, PYTHONPATH=str(path))
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--designs", str(designs),
               "--seed", str(seed)]
        self.path = path
        self.proc = subprocess.Popen(cmd, cwd=path, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True)

    def ask(self, name: str, i: int) -> dict:
        self.proc.stdin.write(f"{name} {i}\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"the worker on {self.path} died (see its stderr above)")
        return json.loads(line)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def summary(runs: list[dict]) -> dict:
    """Median seconds, plans, mean accessibility and phase shares of one side's designs."""
    total = sum(r["seconds"] for r in runs)
    phases: dict = defaultdict(float)
    for r in runs:
        for k, v in r["phases"].items():
            phases[k] += v / total
    shares = dict(sorted(phases.items(), key=lambda kv: -kv[1]))
    shares["rest"] = 1.0 - sum(shares.values())
    return {"median_s": statistics.median(r["seconds"] for r in runs), "plans": sum(r["plans"] for r in runs),
            "accessibility": float(np.mean([r["accessibility"] for r in runs])), "phases": shares,
            "invalid_start": sum(r["invalid_start"] for r in runs), "start_moved": sum(r["start_moved"] for r in runs)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--designs", type=int, default=32, help="random designs per study")
    parser.add_argument("--studies", nargs="+", default=list(STUDIES), choices=CHOICES)
    parser.add_argument("--seed", type=int, default=1, help="seed of the designs and of the evaluations")
    parser.add_argument("--baseline", default=BASELINE, help="the commit to compare with")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.designs < 1:
        parser.error("--designs must be >= 1")
    if args.worker:
        Worker(args.seed, args.designs).serve()
        return

    now, then, paired = {}, {}, {}
    with tempfile.TemporaryDirectory(prefix="cedo-baseline-") as tmp:
        base = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(base), args.baseline],
                       check=True)
        sides = []
        try:
            sides = [Side(base, args.designs, args.seed), Side(ROOT, args.designs, args.seed)]
            for name in args.studies:
                runs: list[list[dict]] = [[], []]
                for i in range(args.designs):
                    # design by design, in alternating order, so drift on a shared machine hits both
                    for k in ((0, 1) if i % 2 == 0 else (1, 0)):
                        runs[k].append(sides[k].ask(name, i))
                then[name], now[name] = summary(runs[0]), summary(runs[1])
                paired[name] = statistics.median(a["seconds"] / b["seconds"] for a, b in zip(*runs, strict=True))
        finally:
            for side in sides:
                side.close()
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)

    out: dict = {"designs": args.designs, "seed": args.seed, "baseline": args.baseline[:10]}
    print(f"{'study':>12} {'plans':>6} {'median [s]':>11} {'baseline [s]':>13} {'speed-up':>9} {'paired':>7} "
          f"{'access.':>8} {'base access.':>13} {'invalid start':>14} {'base':>5} {'moved':>6} {'base':>5}")
    for name in args.studies:
        a, b = now[name], then[name]
        ratio = b["median_s"] / a["median_s"]
        print(f"{name:>12} {a['plans']:6d} {a['median_s']:11.3f} {b['median_s']:13.3f} {ratio:9.2f} "
              f"{paired[name]:7.2f} {a['accessibility']:8.2f} {b['accessibility']:13.2f} {a['invalid_start']:14d} "
              f"{b['invalid_start']:5d} {a['start_moved']:6d} {b['start_moved']:5d}")
        for side, r in (("now", a), ("baseline", b)):
            print(f"{'':>12} {side:>8}: " + ", ".join(f"{k} {v:.0%}" for k, v in r["phases"].items()))
        out[name] = {"median_s": round(a["median_s"], 4), "baseline_median_s": round(b["median_s"], 4),
                     "speedup": round(ratio, 2), "paired_speedup": round(paired[name], 2),
                     "plans": a["plans"], "baseline_plans": b["plans"],
                     "accessibility": round(a["accessibility"], 3),
                     "baseline_accessibility": round(b["accessibility"], 3),
                     "invalid_start": a["invalid_start"], "baseline_invalid_start": b["invalid_start"],
                     "start_moved": a["start_moved"], "baseline_start_moved": b["start_moved"],
                     "phases": {k: round(v, 3) for k, v in a["phases"].items()},
                     "baseline_phases": {k: round(v, 3) for k, v in b["phases"].items()}}
    print(f"median seconds per evaluate_design over {args.designs} seeded random designs per study, one core, "
          f"measured side by side with {args.baseline[:10]}; phases: share of the timed seconds.")
    met = [out[s]["speedup"] >= TARGET_SPEEDUP for s in TARGET_STUDIES if s in out]
    ok = bool(met) and all(met)
    print(f"target: {', '.join(TARGET_STUDIES)} >= {TARGET_SPEEDUP:g}x: "
          + (("met" if ok else "NOT MET") if met else "not measured (neither study was asked for)"))
    out["targets_met"] = ok
    print(json.dumps(out))


if __name__ == "__main__":
    main()
