"""The noise band of a design: how far its scores move when nothing a designer chooses changes.

A design's scores come from plans, and a plan depends on its random numbers (the planner seed)
and on where exactly each part sits: the same layout built a millimetre off, or planned from
other random numbers, can score differently. :func:`noise_band` evaluates a design again
(``moo.study.evaluate_design``, as a run does) with :data:`OTHER_SEEDS` other planner seeds and,
with the run's seed, :data:`NUDGES` copies of it with every variable moved by one step a designer
builds to (1 mm, 0.1 degree: ``moo.report.display.step``), up or down, seeded by the run's seed.
Its band is, per objective, the lowest and the highest of these and of the design's own score.

The report and the command line show the knee design's band beside the front, and name the
objectives whose whole span on the front lies within it: there, the order of the front designs
is noise, not a choice (``bench/robustness.py`` measures the same over many designs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..search.results import StudyResult
from ..space import VariableKind
from ..study import Study
from .again import objectives_again
from .display import objective_text, step

OTHER_SEEDS = 2     # planner seeds besides the run's: seed + 1, seed + 2
NUDGES = 2          # copies moved by one buildable step in every variable


@dataclass(frozen=True)
class NoiseBand:
    """Design ``number``'s objectives (study order) at their lowest and highest over the
    re-evaluations, and each objective's span over the front."""

    number: int
    objectives: tuple
    low: tuple
    high: tuple
    front_low: tuple
    front_high: tuple
    seeds: tuple

    @property
    def within_noise(self) -> list[str]:
        """The objectives whose span on the front is at most the band's width."""
        return [o for o, lo, hi, flo, fhi in zip(self.objectives, self.low, self.high, self.front_low,
                                                 self.front_high, strict=True) if fhi - flo <= hi - lo]

    def text(self) -> str:
        """One sentence: the band of each objective, then the objectives the front cannot rank."""
        bands = ", ".join(f"{o} {_span(lo, hi)}" for o, lo, hi in zip(self.objectives, self.low, self.high,
                                                                        strict=True))
        seeds = ", ".join(str(s) for s in self.seeds)
        text = (f"noise band of design #{self.number} (evaluated again with planner seeds {seeds}, and with every "
                f"variable moved by 1 mm / 0.1 deg in {NUDGES} copies): {bands}")
        within = self.within_noise
        if within:
            text += (f"; on the front, {', '.join(within)} {'varies' if len(within) == 1 else 'vary'} no more than "
                     "that: the front's order there is noise, not a choice")
        else:
            text += "; a difference between front designs smaller than its band is noise, not a choice"
        return text


def _span(lo: float, hi: float) -> str:
    return objective_text(lo) if objective_text(lo) == objective_text(hi) else \
        f"{objective_text(lo)}\u2013{objective_text(hi)}"


def nudged(study: Study, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``x`` with every real variable of a known unit moved one buildable step up or down (kept in
    its bounds)."""
    space = study.space
    y = np.asarray(x, dtype=float).copy()
    for i, variable in enumerate(space.variables):
        s = step(variable)
        if s is not None and variable.kind is VariableKind.REAL:
            y[i] = float(np.clip(y[i] + s * rng.choice((-1.0, 1.0)), space.xl[i], space.xu[i]))
    return space.canonical(y)


def band_jobs(study: Study, result: StudyResult, index: int) -> list[tuple[np.ndarray, int]]:
    """The (x, planner seed) that :func:`noise_band` evaluates for row ``index``."""
    x = np.asarray(result.X[index], dtype=float)
    rng = np.random.default_rng(result.seed)
    seeds = [result.seed + k for k in range(1, OTHER_SEEDS + 1)]
    return [(x, s) for s in seeds] + [(nudged(study, x, rng), result.seed) for _ in range(NUDGES)]


def noise_band(study: Study, result: StudyResult, index: int, n_jobs: int | None = None) -> NoiseBand:
    """Row ``index`` of ``result`` evaluated again (module docstring; ``moo.report.again``), on
    ``n_jobs`` processes (default 2, at most the CPUs; the run's loky workers when they are up)."""
    jobs = band_jobs(study, result, index)
    values = objectives_again(study, jobs, n_jobs)
    seeds = [s for _, s in jobs[:OTHER_SEEDS]]
    V = np.vstack([np.asarray(result.F[index], dtype=float)[None, :], np.array(values)])
    front = np.asarray(result.F, dtype=float)[np.asarray(result.front, dtype=int)]
    return NoiseBand(number=result.number(index), objectives=tuple(study.objectives),
                     low=tuple(V.min(axis=0).tolist()), high=tuple(V.max(axis=0).tolist()),
                     front_low=tuple(front.min(axis=0).tolist()), front_high=tuple(front.max(axis=0).tolist()),
                     seeds=(result.seed, *seeds))
