"""Benchmark: how much of each objective is the design's, and how much is noise (issue 23).

Run from the repository root:
    python -m bench.robustness [--studies workstation maintenance] [--designs 12] [--seeds 1 2 3]
                               [--nudges 3] [--sample-seed 0] [--n-jobs 2] [--held both]
                               [--attempts K]

Per study, ``--designs`` designs: the design space's centre and seeded uniform random designs.
Each is evaluated (``moo.study.evaluate_design``, as a run evaluates it) with every planner seed
of ``--seeds``, and ``--nudges`` times more with planner seed 1 after moving every variable by one
step a designer can build (1 mm, 0.1 degree: ``moo.report.display.step``) up or down, seeded, within
its bounds. Per objective:

- its range over designs: max - min over the designs, planner seed 1;
- the seed spread of a design: max - min over the planner seeds;
- the 1 mm spread of a design: max - min over the design and its nudged copies (planner seed 1);

and each spread as a share of the range, the median and the largest over the designs. With
``--held both`` (the default) each study is measured twice on the same designs and nudges: scored
in the planner's end posture (``EvaluationSettings(predict_posture=False)``, as before issue 23)
and in the predicted held posture (``ergo.held_posture``, the default), side by side. Issue 23
asks for a seed spread of at most 5 % and a 1 mm spread of at most 10 % of the range, on the main
job and on maintenance. ``--attempts`` sets the plans per case of accessibility for every study
(1: the cases reached). The figures are counts and scores, not times: a busy machine changes how
long this takes (about a minute a study on 2 cores), not what it prints. Ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

SEED_TARGET, NUDGE_TARGET = 0.05, 0.10       # issue 23: shares of the range over designs


def _objectives(study, x: np.ndarray, seed: int) -> list[float]:
    from moo.study import evaluate_design

    values = evaluate_design(study, x, seed).objectives
    return [float(values[name]) for name in study.objectives]


def _designs(space, n: int, rng: np.random.Generator) -> np.ndarray:
    lo, hi = np.asarray(space.xl, float), np.asarray(space.xu, float)
    random = lo + rng.random((n - 1, len(lo))) * (hi - lo)
    return np.array([space.canonical(x) for x in np.vstack([space.centre(), random])])


def _shares(spreads: np.ndarray, span: float) -> tuple[float, float] | None:
    if span <= 0:
        return None
    share = spreads / span
    return float(np.median(share)), float(share.max())


def measure(reference: str, n_designs: int, seeds: list[int], n_nudges: int, sample_seed: int,
            n_jobs: int, predict_posture: bool = True, attempts: int | None = None) -> dict:
    import dataclasses

    from joblib import Parallel, delayed

    from moo.report.noise import nudged
    from moo.search.loader import resolve_study

    study, _ = resolve_study(reference)
    ev = dataclasses.replace(study.evaluation, predict_posture=predict_posture)
    if attempts is not None:
        ev = dataclasses.replace(ev, accessibility_attempts=attempts)
    study = dataclasses.replace(study, evaluation=ev)
    rng = np.random.default_rng(sample_seed)
    X = _designs(study.space, n_designs, rng)
    nudges = np.array([[nudged(study, x, rng) for _ in range(n_nudges)] for x in X])
    jobs = [(x, s) for x in X for s in seeds] + [(y, seeds[0]) for row in nudges for y in row]
    values = Parallel(n_jobs=n_jobs)(delayed(_objectives)(study, x, s) for x, s in jobs)
    V = np.array(values)
    by_seed = V[: len(X) * len(seeds)].reshape(len(X), len(seeds), -1)         # (designs, seeds, objectives)
    by_nudge = V[len(X) * len(seeds):].reshape(len(X), n_nudges, -1)
    nudge_set = np.concatenate([by_seed[:, :1], by_nudge], axis=1)
    out = {"study": reference, "held": "predicted" if predict_posture else "planner's end", "designs": n_designs,
           "attempts": ev.accessibility_attempts,
           "seeds": seeds, "nudges": n_nudges, "objectives": {}}
    for j, name in enumerate(study.objectives):
        span = float(np.ptp(by_seed[:, 0, j]))
        seed_spread = np.ptp(by_seed[:, :, j], axis=1)
        nudge_spread = np.ptp(nudge_set[:, :, j], axis=1)
        out["objectives"][name] = {"range": span, "seed_share": _shares(seed_spread, span),
                                   "nudge_share": _shares(nudge_spread, span),
                                   "designs_moved_by_seed": int(np.sum(seed_spread > 0)),
                                   "designs_moved_by_1mm": int(np.sum(nudge_spread > 0))}
    return out


def _text(share: tuple[float, float] | None) -> str:
    return "constant over designs" if share is None else f"median {share[0]:6.1%}, max {share[1]:6.1%}"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--studies", nargs="+", default=["workstation", "maintenance"])
    parser.add_argument("--designs", type=int, default=12)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--nudges", type=int, default=3)
    parser.add_argument("--sample-seed", type=int, default=0)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--held", choices=["both", "predicted", "planner"], default="both",
                        help="score the predicted held posture, the planner's end, or both side by side")
    parser.add_argument("--attempts", type=int, default=None,
                        help="plans per case for accessibility (EvaluationSettings.accessibility_attempts; "
                             "default: the study's)")
    args = parser.parse_args(argv)
    results = []
    modes = {"both": (False, True), "predicted": (True,), "planner": (False,)}[args.held]
    for reference, predict in [(r, p) for r in args.studies for p in modes]:
        r = measure(reference, args.designs, args.seeds, args.nudges, args.sample_seed, args.n_jobs, predict,
                    args.attempts)
        results.append(r)
        print(f"{reference} ({r['held']}, K = {r['attempts']}): {args.designs} designs, planner seeds {args.seeds}, "
              f"{args.nudges} nudges of 1 mm / 0.1 deg")
        for name, o in r["objectives"].items():
            print(f"  {name:14s} range {o['range']:8.4g}   seed spread {_text(o['seed_share'])}   "
                  f"1 mm spread {_text(o['nudge_share'])}")
        met = all((o["seed_share"] is None or o["seed_share"][0] <= SEED_TARGET)
                  and (o["nudge_share"] is None or o["nudge_share"][0] <= NUDGE_TARGET)
                  for o in r["objectives"].values())
        r["median_targets_met"] = met
        print(f"  issue 23's targets (seed <= {SEED_TARGET:.0%}, 1 mm <= {NUDGE_TARGET:.0%} of the range, "
              f"medians): {'met' if met else 'not met'}", flush=True)
    record = {"results": results}
    print(json.dumps(record))
    return record


if __name__ == "__main__":
    main()
