"""Designs evaluated again for the displays, on the workers, once per process.

The rounded check (``moo.report.display.rounded_check``) and the noise band
(``moo.report.noise.noise_band``) evaluate designs again (``moo.study.evaluate_design``, as a run
does). The report needs them for every selected design, and the command line's summary after it
for the knee again: :func:`objectives_again` evaluates a batch on the loky workers (the run's, when
they are still up) and keeps what it got, so that the summary reads the report's instead of
planning the same designs twice. An evaluation is a function of the study, the design and the
seed, so a kept one is the one it would compute.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from ..search.problem import DEFAULT_N_JOBS, cpu_count
from ..study import Study, evaluate_design

KEEP = 64       # evaluations kept, the newest
_kept: OrderedDict = OrderedDict()      # (id(study), x bytes, seed) -> (study, objectives)


def _objectives(study: Study, x: np.ndarray, seed: int) -> tuple:
    values = evaluate_design(study, x, seed).objectives
    return tuple(float(values[o]) for o in study.objectives)


def objectives_again(study: Study, jobs: Sequence[tuple[np.ndarray, int]], n_jobs: int | None = None) -> list[tuple]:
    """The objectives (study order) of each (design x, planner seed) of ``jobs``, those not kept
    evaluated on ``n_jobs`` processes (default 2, at most the CPUs; 1: here)."""
    from joblib import Parallel, delayed

    xs = [study.space.canonical(np.asarray(x, dtype=float)) for x, _ in jobs]
    keys = [(id(study), x.tobytes(), int(seed)) for x, (_, seed) in zip(xs, jobs, strict=True)]
    todo = {k: (x, k[2]) for k, x in zip(keys, xs, strict=True) if k not in _kept or _kept[k][0] is not study}
    if todo:
        n_jobs = min(DEFAULT_N_JOBS if n_jobs is None else int(n_jobs), cpu_count(), len(todo))
        if n_jobs <= 1:
            values = [_objectives(study, x, s) for x, s in todo.values()]
        else:
            values = Parallel(n_jobs=n_jobs)(delayed(_objectives)(study, x, s) for x, s in todo.values())
        for k, v in zip(todo, values, strict=True):
            _kept[k] = (study, v)       # the study itself, so that its id is not another's while kept
            _kept.move_to_end(k)
    got = [_kept[k][1] for k in keys]
    while len(_kept) > KEEP:
        _kept.popitem(last=False)
    return got


def forget() -> None:
    """Drop every kept evaluation (a benchmark that times the report again)."""
    _kept.clear()
