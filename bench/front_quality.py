"""Benchmark: the hypervolume of NSGA-II's front against random search's, same evaluations.

Run from the repository root:
    python -m bench.front_quality [--seeds 1 2 3 4 5] [--studies rrr_layout workstation] [--evaluations 0]

For each study and seed, two searches of the study's design space get the same number of
evaluations:

- NSGA-II exactly as ``cedo run`` runs it: ``moo.search.run.run_study`` (pymoo's NSGA-II, LHS start,
  duplicates eliminated, 2 workers), with the study's own ``pop_size`` and ``n_gen``, writing its
  archive to a temporary folder (no plots, no report). Its designs are every design it evaluated
  (the archive), not only its last population.
- Random search: as many distinct designs as NSGA-II evaluated, drawn uniformly in the design
  space from ``numpy.random.default_rng([seed, RANDOM_STREAM])`` and evaluated by
  ``moo.search.problem.Evaluator`` (``moo.study.evaluate_design``, the same study seed, 2 workers).

``--evaluations E`` caps both, equally: when E is below the study's ``pop_size * n_gen``,
NSGA-II runs with ``pop_size' = min(pop_size, E)`` and ``n_gen' = E // pop_size'`` generations,
and random search gets as many designs. By default there is no cap (0): the studies' own budgets
(rrr_layout 20 x 10 = 200, workstation 24 x 10 = 240) set the run time (with the office study,
24 x 12 = 288, it took 8.5-9.5 min on a busy 2-core machine, about a third of it rrr_layout).

The hypervolume of each search is that of its feasible designs (every constraint of the study
met, G <= 0, as NSGA-II's constraint handling and ``cedo``'s front define them; a design that
failed in the study's code is infeasible; no feasible design: 0). Both searches share one
normalisation and one reference point, fixed in advance and independent of either archive: each
minimised objective scaled to [0, 1] by its natural range in ``ergo.objectives`` (accessibility
by the number of cases, RULA 1-7, ...), the reference point ``moo.search.indicators.HV_REFERENCE`` (1.1)
on every axis, as ``cedo``'s own hypervolume plot has it, computed by pymoo's HV. The figure is
divided by the reference box's volume (1.1 ** n_obj), so it lies in [0, 1].

Prints a table per study (per seed: evaluations, feasible designs, front sizes, HV of each,
their ratio, seconds), then exactly one JSON line: per study the median HV of each method and
whether NSGA-II's median beats random's. Target: NSGA-II's median HV above random's on every
study.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from kinematics.errors import InputError
from moo.search.archive import ARCHIVE, Archive
from moo.search.indicators import HV_REFERENCE, hypervolume, minimised, non_dominated
from moo.search.loader import load_study
from moo.search.problem import Evaluator
from moo.search.run import run_study
from moo.study import Study

STUDIES = ("rrr_layout", "workstation")     # the paper's robots and the main job (cedo run)
SEEDS = (1, 2, 3, 4, 5)
DEFAULT_EVALUATIONS = 0      # no cap: the studies' own pop_size x n_gen
N_JOBS = 2
RANDOM_STREAM = 7919        # the random search's own stream, apart from NSGA-II's seed


def budget(study: Study, evaluations: int | None) -> tuple[int, int]:
    """(pop_size, n_gen) for NSGA-II: the study's own, capped at ``evaluations`` (None or 0: no cap)."""
    pop_size, n_gen = study.pop_size, study.n_gen
    if not evaluations or evaluations >= pop_size * n_gen:
        return pop_size, n_gen
    pop_size = min(pop_size, evaluations)
    return pop_size, evaluations // pop_size


def normalised_hv(study: Study, F: np.ndarray, G: np.ndarray) -> tuple[float, int, int]:
    """(HV in [0, 1], feasible designs, front size) of minimised objectives F (N, n_obj) under
    constraints G (N, n_constr): the feasible designs only, natural-range normalisation."""
    feasible = np.all(G <= 0, axis=1) if G.size else np.ones(len(F), dtype=bool)
    F = F[feasible]
    if not len(F):
        return 0.0, 0, 0
    front = F[non_dominated(F)]
    return hypervolume(study, front) / HV_REFERENCE ** F.shape[1], int(len(F)), int(len(front))


def nsga2(study: Study, seed: int, pop_size: int, n_gen: int, n_jobs: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Run NSGA-II as ``cedo run`` does; (F minimised, G) of every successful evaluation and the
    number of designs it evaluated (failed ones included)."""
    with tempfile.TemporaryDirectory(prefix="front_quality_") as tmp:
        out = Path(tmp) / study.name
        result = run_study(study, seed=seed, pop_size=pop_size, n_gen=n_gen, n_jobs=n_jobs, out=out)
        with Archive(out / ARCHIVE) as archive:
            n_failed = len(archive.failures())
    return minimised(study, result.F), result.G, len(result.X) + n_failed


def random_designs(study: Study, n: int, seed: int) -> np.ndarray:
    """(n, n_var) distinct canonical designs, uniform in the design space, seeded."""
    space = study.space
    rng = np.random.default_rng([seed, RANDOM_STREAM])
    X, seen = [], set()
    while len(X) < n:
        x = space.canonical(space.xl + rng.random(len(space)) * (space.xu - space.xl))
        if x.tobytes() not in seen:
            seen.add(x.tobytes())
            X.append(x)
    return np.array(X).reshape(n, len(space))


def random_search(study: Study, seed: int, n: int, n_jobs: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Evaluate n random designs; (F minimised, G) of each (a failed one infeasible) and the
    number of designs evaluated."""
    evaluator = Evaluator(study, seed, archive=None, n_jobs=n_jobs)
    F, G, _ = evaluator.evaluate(random_designs(study, n, seed))
    return F, G, evaluator.n_computed


def compare(name: str, seeds: list[int], evaluations: int | None, n_jobs: int = N_JOBS) -> dict:
    """Both searches on one study for every seed: per seed figures and the medians."""
    study = load_study(f"studies.{name}:STUDY")
    pop_size, n_gen = budget(study, evaluations)
    rows = []
    for seed in seeds:
        t0 = time.perf_counter()
        F, G, n_nsga2 = nsga2(study, seed, pop_size, n_gen, n_jobs)
        t1 = time.perf_counter()
        Fr, Gr, n_random = random_search(study, seed, n_nsga2, n_jobs)
        t2 = time.perf_counter()
        hv, feasible, front = normalised_hv(study, F, G)
        hv_r, feasible_r, front_r = normalised_hv(study, Fr, Gr)
        rows.append({"seed": seed, "evaluations_nsga2": n_nsga2, "evaluations_random": n_random,
                     "feasible_nsga2": feasible, "feasible_random": feasible_r, "front_nsga2": front,
                     "front_random": front_r, "hv_nsga2": hv, "hv_random": hv_r,
                     "seconds_nsga2": t1 - t0, "seconds_random": t2 - t1})
    median, median_r = (statistics.median(r[k] for r in rows) for k in ("hv_nsga2", "hv_random"))
    return {"study": name, "pop_size": pop_size, "n_gen": n_gen, "rows": rows,
            "median_hv_nsga2": median, "median_hv_random": median_r, "nsga2_beats_random": median > median_r}


def _ratio(a: float, b: float) -> float | None:
    return a / b if b > 0 else None


def print_table(res: dict) -> None:
    print(f"\nstudy {res['study']}: NSGA-II pop {res['pop_size']} x {res['n_gen']} generations against random "
          f"search, same evaluations; HV normalised to [0, 1]")
    print(f"  {'seed':>4} {'evals':>11} {'feasible':>9} {'front':>7} {'HV NSGA-II':>10} {'HV random':>10} "
          f"{'ratio':>7} {'seconds':>11}")
    for r in res["rows"]:
        ratio = _ratio(r["hv_nsga2"], r["hv_random"])
        print(f"  {r['seed']:>4} {r['evaluations_nsga2']:>5}/{r['evaluations_random']:<5} "
              f"{r['feasible_nsga2']:>4}/{r['feasible_random']:<4} {r['front_nsga2']:>3}/{r['front_random']:<3} "
              f"{r['hv_nsga2']:>10.4f} {r['hv_random']:>10.4f} {'inf' if ratio is None else f'{ratio:.3f}':>7} "
              f"{r['seconds_nsga2']:>5.0f}/{r['seconds_random']:<5.0f}")
    ratio = _ratio(res["median_hv_nsga2"], res["median_hv_random"])
    print(f"  median HV: NSGA-II {res['median_hv_nsga2']:.4f}, random {res['median_hv_random']:.4f}, ratio "
          f"{'inf' if ratio is None else f'{ratio:.3f}'}; NSGA-II beats random: {res['nsga2_beats_random']}"
          "  (columns a/b: NSGA-II/random)")


def summary(results: list[dict], seeds: list[int], evaluations: int | None, seconds: float) -> dict:
    """The JSON line: per study the medians, the per-seed HVs and evaluations, the target."""
    studies = {}
    for res in results:
        rows = res["rows"]
        studies[res["study"]] = {
            "pop_size": res["pop_size"], "n_gen": res["n_gen"],
            "median_hv_nsga2": round(res["median_hv_nsga2"], 6), "median_hv_random": round(res["median_hv_random"], 6),
            "median_ratio": (None if (q := _ratio(res["median_hv_nsga2"], res["median_hv_random"])) is None
                             else round(q, 4)),
            "nsga2_beats_random": res["nsga2_beats_random"],
            "hv_nsga2": [round(r["hv_nsga2"], 6) for r in rows], "hv_random": [round(r["hv_random"], 6) for r in rows],
            "evaluations_nsga2": [r["evaluations_nsga2"] for r in rows],
            "evaluations_random": [r["evaluations_random"] for r in rows]}
    return {"seeds": seeds, "evaluations_cap": evaluations or None, "studies": studies,
            "target_nsga2_beats_random_on_every_study": all(s["nsga2_beats_random"] for s in studies.values()),
            "seconds": round(seconds, 1)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--studies", nargs="+", default=list(STUDIES), metavar="NAME")
    parser.add_argument("--evaluations", type=int, default=DEFAULT_EVALUATIONS, metavar="E",
                        help=f"cap on each method's evaluations per run (default {DEFAULT_EVALUATIONS}; 0: the "
                             "study's pop_size x n_gen)")
    parser.add_argument("--n-jobs", type=int, default=N_JOBS, metavar="J", help=f"workers (default {N_JOBS})")
    args = parser.parse_args(argv)
    if args.evaluations < 0 or args.evaluations == 1:
        parser.error(f"--evaluations: {args.evaluations}; allowed: 0 (no cap) or at least 2")
    for name in args.studies:       # a wrong name stops the run before any search starts
        try:
            load_study(f"studies.{name}:STUDY")
        except InputError as exc:
            parser.error(f"--studies: {exc}")
    start = time.perf_counter()
    results = []
    for name in args.studies:
        results.append(compare(name, args.seeds, args.evaluations, args.n_jobs))
        print_table(results[-1])
    print(json.dumps(summary(results, args.seeds, args.evaluations, time.perf_counter() - start)))


if __name__ == "__main__":
    main()
