"""The evaluation fingerprint: one SHA-256 digest per built-in study of everything a design's
evaluation decides, to show that a change which should not change results did not.

Run from the repository root:  python -m bench.fingerprint [--designs 32] [--seed 1] [--studies ...]

For each study, ``--designs`` seeded random designs (uniform in the design space) are planned
(``moo.study.plan_design``) and scored (``ergo.evaluate.score_case``), one after the other. The
digest covers, per design: the design vector, F and G, and per case the plan's status, budget,
every posture of its path, its D along the path, its count of collision checks, every
intervention (agent, step, distances, helped, detail), and the case's score breakdown without
its timings. Two trees with the same digests evaluate these designs identically, bit for bit.
Prints one line per study and then one JSON line. The word "fingerprint" in commit messages
means these digests (tests/__init__.py says so too).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import time

import numpy as np

from ergo.evaluate import score_case
from moo.study import design_result, plan_design

STUDIES = ("maintenance", "office", "rrr_layout", "workstation")


def _feed(h, value) -> None:
    """Hash a breakdown value: dicts by sorted key, floats by their bits, arrays by bytes."""
    if isinstance(value, dict):
        for k in sorted(value):
            if k == "seconds":
                continue
            h.update(str(k).encode())
            _feed(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(b"[%d" % len(value))
        for v in value:
            _feed(h, v)
    elif isinstance(value, np.ndarray):
        h.update(str(value.dtype).encode() + str(value.shape).encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, float):
        h.update(np.float64(value).tobytes())
    else:
        h.update(repr(value).encode())


def design_digest(study, x: np.ndarray, seed: int):
    """Update a digest with one design's evaluation; returns (digest bytes, plans)."""
    h = hashlib.sha256()
    t0 = time.perf_counter()
    scene, cases = plan_design(study, x, seed)
    scores = [score_case(case, scene, study.evaluation) for case in cases]
    result = design_result(study, study.space.canonical(x), scores, time.perf_counter() - t0)
    _feed(h, result.x)
    _feed(h, result.F)
    _feed(h, result.G)
    for case in cases:
        r = case.result
        _feed(h, [r.status.value, r.budget, r.path, r.distances, float(r.distance), r.n_collision_checks])
        _feed(h, [[e.agent, e.step, e.distance_before, e.distance_after, e.helped, e.detail]
                  for e in r.interventions])
    _feed(h, result.evaluation.as_dict())
    return h.digest(), len(cases)


def study_digest(name: str, designs: int, seed: int) -> tuple[str, float]:
    study = importlib.import_module(f"studies.{name}").STUDY
    space = study.space
    X = space.xl + np.random.default_rng(seed).random((designs, len(space))) * (space.xu - space.xl)
    h = hashlib.sha256()
    t0 = time.perf_counter()
    for x in X:
        h.update(design_digest(study, x, seed)[0])
    return h.hexdigest(), time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--designs", type=int, default=32, help="random designs per study")
    parser.add_argument("--seed", type=int, default=1, help="seed of the designs and of the evaluations")
    parser.add_argument("--studies", nargs="+", default=list(STUDIES), choices=STUDIES)
    args = parser.parse_args()
    out = {}
    for name in args.studies:
        digest, seconds = study_digest(name, args.designs, args.seed)
        out[name] = digest
        print(f"{name:12s} {digest}  ({seconds:.1f} s)", flush=True)
    print(json.dumps({"seed": args.seed, "designs": args.designs, "digests": out}))


if __name__ == "__main__":
    main()
