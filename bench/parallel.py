"""Benchmark: one generation's evaluation on 2 workers against 1, and the cost of one design.

Run from the repository root:  python bench/parallel.py [--study NAME] [--n-designs N] [--repeats R]

A batch of distinct designs (a seeded uniform sample of the study's space) is evaluated with
``moo.search.problem.Evaluator(study, seed, archive=None, n_jobs=1)`` and with ``n_jobs=2`` (loky), a
fresh evaluator each time so nothing is cached, the two interleaved in one run and their order
alternated between repeats. The loky workers and numba are warmed up first on a small batch
of other designs, so neither process start-up nor compilation is measured. Both must give the
identical F. The default study is the heaviest built-in one found (the mannequin studies before
the RRR robots). Prints medians [s] and the speed-up, then exactly one JSON line.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import sys
import time

import numpy as np

from moo.search.loader import load_study
from moo.search.problem import Evaluator

PREFERRED = ("office", "maintenance", "rrr_layout")    # heaviest per design first
SEED = 1


def default_study() -> str:
    for name in PREFERRED:
        if importlib.util.find_spec(f"studies.{name}") is not None:
            return name
    raise SystemExit("bench/parallel.py: none of the studies " + ", ".join(PREFERRED) + " exists")


def designs(study, n: int, seed: int) -> np.ndarray:
    """(n, n_var) distinct canonical designs, uniform over the space."""
    space = study.space
    rng = np.random.default_rng(seed)
    X = space.xl + rng.random((n, len(space))) * (space.xu - space.xl)
    X = np.array([space.canonical(x) for x in X])
    if len({x.tobytes() for x in X}) != n:
        raise SystemExit(f"bench/parallel.py: the space of {study.name!r} has fewer than {n} distinct designs")
    return X


def timed(study, X: np.ndarray, n_jobs: int) -> tuple[float, np.ndarray, list]:
    """Wall time [s] of one batch, its F, and each design's own evaluation time [s]."""
    own: list = []
    evaluator = Evaluator(study, SEED, archive=None, n_jobs=n_jobs, backend="loky",
                          on_result=lambda result: own.append(result.seconds))
    start = time.perf_counter()
    F, _ = evaluator(X)
    return time.perf_counter() - start, F, own


def list_schedule(durations: list, workers: int) -> float:
    """The makespan [s] of the durations handed in order to whichever worker is free first:
    the best two workers can do with this batch, start-up and transfers left out."""
    free = [0.0] * workers
    for d in durations:
        k = free.index(min(free))
        free[k] += d
    return max(free)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--study", default=None, help="a built-in study (default: " + " or ".join(PREFERRED) + ")")
    parser.add_argument("--n-designs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    load = os.getloadavg()[0]          # before this run adds its own
    name = args.study or default_study()
    study = load_study(f"studies.{name}:STUDY")
    X = designs(study, args.n_designs, seed=0)
    warm = designs(study, 4, seed=12345)

    # Warm up: numba in this process, then the two loky workers (each gets two designs).
    timed(study, warm[:1], 1)
    timed(study, warm, 2)

    t1, t2, Fs, ideal = [], [], [], []
    for r in range(args.repeats):
        order = (1, 2) if r % 2 == 0 else (2, 1)
        for n_jobs in order:
            seconds, F, own = timed(study, X, n_jobs)
            (t1 if n_jobs == 1 else t2).append(seconds)
            Fs.append(F)
            if n_jobs == 1:         # in submission order: one worker completes them in order
                ideal.append(sum(own) / list_schedule(own, 2))
    identical = all(np.array_equal(Fs[0], F) for F in Fs[1:])
    s1, s2 = statistics.median(t1), statistics.median(t2)
    n = len(X)
    print(f"study {name}: {n} designs x {len(study.members)} people/robots x {len(study.tasks)} tasks, "
          f"{args.repeats} repeats interleaved, {os.cpu_count()} cores")
    print(f"  1 worker : {s1:7.3f} s  (runs: {', '.join(f'{t:.3f}' for t in t1)})  {s1 / n:.4f} s/design")
    print(f"  2 workers: {s2:7.3f} s  (runs: {', '.join(f'{t:.3f}' for t in t2)})  {s2 / n:.4f} s/design")
    print(f"  speed-up {s1 / s2:.2f}x (target >= 1.8x); identical F: {identical}")
    print(f"  the best 2 workers could do with these designs' own times: {statistics.median(ideal):.2f}x; "
          f"load average before: {load:.2f} (other work on the machine lowers the speed-up)")
    print(json.dumps({"study": name, "n_designs": n, "seconds_1": round(s1, 4), "seconds_2": round(s2, 4),
                      "speedup": round(s1 / s2, 3), "seconds_per_design_1": round(s1 / n, 5),
                      "seconds_per_design_2": round(s2 / n, 5), "identical": identical,
                      "ideal_speedup": round(statistics.median(ideal), 3), "load_average": round(load, 2)}))
    if not identical:
        sys.exit(1)


if __name__ == "__main__":
    main()
