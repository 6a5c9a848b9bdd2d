"""Benchmark: the hypervolume of each search algorithm's front, against random search and a run
with 5 times the budget, at the same number of evaluations.

Run from the repository root:
    python -m bench.front_quality [--seeds 1 2 3 4 5] [--studies workstation maintenance]
        [--algorithms nsga2 nsga3 smsemoa agemoea2 random] [--evaluations 0] [--factor 5]

For each study and seed, every method searches the study's design space with the same number
of evaluations:

- each algorithm of ``moo.search.algorithms`` (NSGA-II, NSGA-III, SMS-EMOA, AGE-MOEA2) exactly
  as ``cedo run`` runs it: ``moo.search.run.run_study`` (LHS start, duplicates eliminated,
  2 workers), with the study's own ``pop_size`` and ``n_gen``, writing its archive to a
  temporary folder (no plots, no report). Its designs are every design it evaluated (the
  archive), not only its last population.
- random search: as many distinct designs as the study's algorithm evaluated, drawn uniformly
  in the design space from ``numpy.random.default_rng([seed, RANDOM_STREAM])`` and evaluated by
  ``moo.search.problem.Evaluator`` (``moo.study.evaluate_design``, the same study seed, 2 workers).
- the reference: the study's own algorithm (``Study.algorithm``, what ``cedo run`` runs) with
  ``--factor`` (5) times the generations. Its first ``n_gen`` generations are that algorithm's
  run at the study's budget (an algorithm does not know when it will be stopped, and each
  design's evaluation depends only on the design and the seed: ``tests/moo/test_run.py``
  checks that the two runs evaluate the same designs), so that run is not made twice (its
  seconds are the reference's, times the share of its designs those generations evaluated).

``--evaluations E`` caps the budget: when E is below the study's ``pop_size * n_gen``, every
algorithm runs with ``pop_size' = min(pop_size, E)`` and ``n_gen' = E // pop_size'``, random
search gets as many designs and the reference ``factor`` times the generations. By default
there is no cap (0): the studies' own budgets.

The hypervolume of a search is that of its feasible designs (every constraint of the study
met, G <= 0, as the algorithms' constraint handling and ``cedo``'s front define them; a design
that failed in the study's code is infeasible; no feasible design: 0). All share one
normalisation and one reference point, fixed in advance and independent of any archive: each
minimised objective scaled to [0, 1] by its natural range in ``ergo.objectives`` (accessibility
by the number of cases, RULA 1-7, ...), the reference point ``moo.search.indicators.HV_REFERENCE``
(1.1) on every axis, as ``cedo``'s own hypervolume plot has it, computed by pymoo's HV, divided
by the reference box's volume (1.1 ** n_obj), so it lies in [0, 1].

Prints a table per study (per seed and method: evaluations, feasible designs, front size, HV,
HV / HV of the reference, HV / HV of random search, seconds), then exactly one JSON line: per
study and method the HVs and ratios per seed and their medians, and whether the study's own
algorithm meets the targets on every seed: at least 0.9 of the reference's HV and 1.2 times
random search's.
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
from moo.search.algorithms import ALGORITHMS, LABELS
from moo.search.archive import ARCHIVE, Archive
from moo.search.indicators import HV_REFERENCE, hypervolume, non_dominated
from moo.search.loader import load_study
from moo.search.problem import Evaluator
from moo.search.run import run_study
from moo.study import Study

STUDIES = ("workstation", "maintenance")     # the main job (cedo run) and the maintenance bay
SEEDS = (1, 2, 3, 4, 5)
METHODS = (*ALGORITHMS, "random")
DEFAULT_EVALUATIONS = 0      # no cap: the studies' own pop_size x n_gen
FACTOR = 5                   # the reference's budget, in times the study's
N_JOBS = 2
RANDOM_STREAM = 7919         # the random search's own stream, apart from the algorithms' seed
TARGET_OF_REFERENCE = 0.9    # the study's algorithm: HV at least this share of the reference's ...
TARGET_OF_RANDOM = 1.2       # ... and at least this many times random search's, on every seed


def budget(study: Study, evaluations: int | None) -> tuple[int, int]:
    """(pop_size, n_gen): the study's own, capped at ``evaluations`` (None or 0: no cap)."""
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


class Run:
    """What one search evaluated: (F minimised, G) of every successful evaluation and the
    generation that asked for it, and the generations of its failed designs."""

    def __init__(self, F: np.ndarray, G: np.ndarray, generation: np.ndarray, failed: np.ndarray,
                 seconds: float) -> None:
        self.F, self.G, self.generation, self.failed, self.seconds = F, G, generation, failed, seconds

    def first(self, n_gen: int, seconds: float) -> Run:
        """The designs its first ``n_gen`` generations evaluated."""
        keep = self.generation <= n_gen
        return Run(self.F[keep], self.G[keep], self.generation[keep], self.failed[self.failed <= n_gen], seconds)

    @property
    def n_evaluated(self) -> int:
        return len(self.F) + len(self.failed)


def search(study: Study, algorithm: str, seed: int, pop_size: int, n_gen: int, n_jobs: int) -> Run:
    """Run ``algorithm`` as ``cedo run`` does, into a temporary folder; what it evaluated."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="front_quality_") as tmp:
        out = Path(tmp) / study.name
        run_study(study, seed=seed, pop_size=pop_size, n_gen=n_gen, n_jobs=n_jobs, out=out, algorithm=algorithm)
        with Archive(out / ARCHIVE) as archive:
            rows = archive.evaluations()
            failed = np.array([f["generation"] for f in archive.failures()], dtype=int)
    n_obj, n_constr = len(study.objectives), len(study.constraint_names)
    F = np.array([r["F"] for r in rows], dtype=float).reshape(len(rows), n_obj)     # as minimised
    G = np.array([r["G"] for r in rows], dtype=float).reshape(len(rows), n_constr)
    return Run(F, G, np.array([r["generation"] for r in rows], dtype=int), failed, time.perf_counter() - t0)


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


def random_search(study: Study, seed: int, n: int, n_jobs: int) -> Run:
    """Evaluate n random designs (a failed one infeasible)."""
    t0 = time.perf_counter()
    evaluator = Evaluator(study, seed, archive=None, n_jobs=n_jobs)
    F, G, _ = evaluator.evaluate(random_designs(study, n, seed))
    return Run(F, G, np.ones(len(F), dtype=int), np.zeros(0, dtype=int), time.perf_counter() - t0)


def one_seed(study: Study, seed: int, methods: list[str], pop_size: int, n_gen: int, factor: int,
             n_jobs: int) -> dict:
    """Every method and the reference on one seed: {method: figures}, "reference" among them."""
    runs = {"reference": search(study, study.algorithm, seed, pop_size, factor * n_gen, n_jobs)}
    for method in methods:
        if method == study.algorithm:   # the reference's first generations: the same run
            share = sum(runs["reference"].generation <= n_gen) / max(len(runs["reference"].F), 1)
            runs[method] = runs["reference"].first(n_gen, runs["reference"].seconds * share)
        elif method != "random":
            runs[method] = search(study, method, seed, pop_size, n_gen, n_jobs)
    if "random" in methods:
        runs["random"] = random_search(study, seed, runs[study.algorithm].n_evaluated
                                       if study.algorithm in runs else pop_size * n_gen, n_jobs)
    figures = {}
    for method, run in runs.items():
        hv, feasible, front = normalised_hv(study, run.F, run.G)
        figures[method] = {"evaluations": run.n_evaluated, "feasible": feasible, "front": front, "hv": hv,
                           "seconds": run.seconds}
    reference = runs["reference"]       # how far it had got after each multiple of the budget
    figures["reference"]["after"] = [round(normalised_hv(study, r.F, r.G)[0], 6) for r in
                                     (reference.first(k * n_gen, 0.0) for k in range(1, factor + 1))]
    for fig in figures.values():
        fig["of_reference"] = _ratio(fig["hv"], figures["reference"]["hv"])
        fig["of_random"] = _ratio(fig["hv"], figures["random"]["hv"]) if "random" in figures else None
    return figures


def compare(name: str, seeds: list[int], methods: list[str], evaluations: int | None, factor: int,
            n_jobs: int = N_JOBS) -> dict:
    """Every method on one study for every seed: per seed figures, the medians, the targets."""
    study = load_study(f"studies.{name}:STUDY")
    pop_size, n_gen = budget(study, evaluations)
    rows = [one_seed(study, seed, methods, pop_size, n_gen, factor, n_jobs) for seed in seeds]
    res = {"study": name, "algorithm": study.algorithm, "pop_size": pop_size, "n_gen": n_gen, "factor": factor,
           "seeds": list(seeds), "rows": rows, "methods": {}}
    for method in ["reference", *methods]:
        per_seed = {key: [row[method][key] for row in rows]
                    for key in ("hv", "of_reference", "of_random", "evaluations", "feasible", "front", "seconds")}
        res["methods"][method] = {**per_seed, **{f"median_{key}": _median(per_seed[key])
                                                 for key in ("hv", "of_reference", "of_random")}}
    res["methods"]["reference"]["after"] = [row["reference"]["after"] for row in rows]
    own = res["methods"].get(study.algorithm)
    res["targets_met"] = None if own is None or "random" not in methods else all(
        q is not None and q >= TARGET_OF_REFERENCE for q in own["of_reference"]) and all(
        q is None or q >= TARGET_OF_RANDOM for q in own["of_random"])
    return res


def _ratio(a: float, b: float) -> float | None:
    """a / b; None when b is 0 (no feasible design to compare with)."""
    return a / b if b > 0 else None


def _median(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return statistics.median(known) if known else None


def _shown(q: float | None, digits: int = 3) -> str:
    return "-" if q is None else f"{q:.{digits}f}"


def print_table(res: dict) -> None:
    label = {**LABELS, "random": "random", "reference": f"{LABELS[res['algorithm']]} x{res['factor']}"}
    print(f"\nstudy {res['study']}: pop {res['pop_size']} x {res['n_gen']} generations for every method; the "
          f"reference: the study's algorithm ({LABELS[res['algorithm']]}) with {res['factor']} x the generations; "
          "HV normalised to [0, 1]")
    print(f"  {'seed':>4} {'method':<14} {'evals':>6} {'feasible':>8} {'front':>5} {'HV':>7} {'HV/ref':>7} "
          f"{'HV/random':>9} {'seconds':>7}")
    for seed, row in zip(res["seeds"], res["rows"], strict=True):
        for method, fig in row.items():
            print(f"  {seed:>4} {label[method]:<14} {fig['evaluations']:>6} {fig['feasible']:>8} {fig['front']:>5} "
                  f"{fig['hv']:>7.4f} {_shown(fig['of_reference']):>7} {_shown(fig['of_random']):>9} "
                  f"{fig['seconds']:>7.0f}")
    for seed, row in zip(res["seeds"], res["rows"], strict=True):
        print(f"  seed {seed}: the reference's HV after 1..{res['factor']} x {res['n_gen']} generations: "
              + ", ".join(f"{hv:.4f}" for hv in row["reference"]["after"]))
    print("  medians over the seeds:")
    for method, m in res["methods"].items():
        print(f"       {label[method]:<14} HV {m['median_hv']:.4f}, HV/ref {_shown(m['median_of_reference'])} "
              f"(lowest {_shown(_lowest(m['of_reference']))}), HV/random {_shown(m['median_of_random'])} "
              f"(lowest {_shown(_lowest(m['of_random']))})")
    print(f"  {LABELS[res['algorithm']]} (the study's) at least {TARGET_OF_REFERENCE} of the reference and "
          f"{TARGET_OF_RANDOM} x random on every seed: {res['targets_met']}")


def _lowest(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return min(known) if known else None


def summary(results: list[dict], evaluations: int | None, seconds: float) -> dict:
    """The JSON line: per study and method the per-seed figures and medians, the targets."""
    def rounded(v):
        return None if v is None else round(v, 6) if isinstance(v, float) else v

    studies = {}
    for res in results:
        studies[res["study"]] = {
            "algorithm": res["algorithm"], "pop_size": res["pop_size"], "n_gen": res["n_gen"],
            "factor": res["factor"], "targets_met": res["targets_met"],
            "methods": {method: {key: ([rounded(v) for v in value] if isinstance(value, list) else rounded(value))
                                 for key, value in m.items() if key != "seconds"}
                        for method, m in res["methods"].items()}}
    return {"seeds": results[0]["seeds"] if results else [], "evaluations_cap": evaluations or None,
            "targets": {"of_reference": TARGET_OF_REFERENCE, "of_random": TARGET_OF_RANDOM}, "studies": studies,
            "seconds": round(seconds, 1)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--studies", nargs="+", default=list(STUDIES), metavar="NAME")
    parser.add_argument("--algorithms", nargs="+", default=list(METHODS), metavar="METHOD",
                        help=f"methods to compare (default: all of {', '.join(METHODS)})")
    parser.add_argument("--evaluations", type=int, default=DEFAULT_EVALUATIONS, metavar="E",
                        help=f"cap on each method's evaluations per run (default {DEFAULT_EVALUATIONS}; 0: the "
                             "study's pop_size x n_gen)")
    parser.add_argument("--factor", type=int, default=FACTOR, metavar="K",
                        help=f"the reference's budget in times the others' (default {FACTOR})")
    parser.add_argument("--n-jobs", type=int, default=N_JOBS, metavar="J", help=f"workers (default {N_JOBS})")
    args = parser.parse_args(argv)
    if args.evaluations < 0 or args.evaluations == 1:
        parser.error(f"--evaluations: {args.evaluations}; allowed: 0 (no cap) or at least 2")
    if args.factor < 1:
        parser.error(f"--factor: {args.factor}; allowed: at least 1")
    for method in args.algorithms:
        if method not in METHODS:
            parser.error(f"--algorithms: {method!r}; allowed: {', '.join(METHODS)}")
    for name in args.studies:       # a wrong name stops the run before any search starts
        try:
            load_study(f"studies.{name}:STUDY")
        except InputError as exc:
            parser.error(f"--studies: {exc}")
    start = time.perf_counter()
    results = []
    for name in args.studies:
        results.append(compare(name, args.seeds, list(dict.fromkeys(args.algorithms)), args.evaluations,
                               args.factor, args.n_jobs))
        print_table(results[-1])
    print(json.dumps(summary(results, args.evaluations, time.perf_counter() - start)))


if __name__ == "__main__":
    main()
