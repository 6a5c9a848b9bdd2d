"""The one registry of objectives: name, sense, natural range, unit and wording.

Evaluation, normalisation and hypervolume, the plots, the report and the command line all read
an objective's facts from here, so a new objective or a changed range is one edit.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kinematics.errors import check_choice, check_int
from kinematics.frozen import FrozenMap


class Sense(enum.Enum):
    """Which way an objective is better, in its natural reading."""

    MAX = "max"
    MIN = "min"

    @property
    def verb(self) -> str:
        """"maximise" or "minimise", for tables."""
        return "maximise" if self is Sense.MAX else "minimise"


@dataclass(frozen=True)
class ObjectiveSpec:
    """What one objective is.

    Attributes
    ----------
    name : the key in ``Study.objectives``, the archive and ``front.csv``
    sense : better when larger (``Sense.MAX``) or smaller (``Sense.MIN``)
    low, high : its natural range; ``high=None`` means "the number of cases" of the study
    unit : a short unit for table headers ("cases reached")
    wording : the long axis label; ``{n_cases}`` and ``{aggregate}`` are filled in from the study
    meaning : one sentence for a designer
    """

    name: str
    sense: Sense
    low: float
    high: float | None
    unit: str
    wording: str
    meaning: str

    @property
    def maximised(self) -> bool:
        """Whether the objective is better when larger."""
        return self.sense is Sense.MAX

    def natural_range(self, n_cases: int) -> tuple[float, float]:
        """(low, high) of the objective for a study of ``n_cases`` (mannequin, task) cases."""
        n_cases = check_int("n_cases", n_cases, low=1)
        return self.low, float(n_cases) if self.high is None else self.high

    def describe_unit(self, n_cases: int, aggregate: str) -> str:
        """The long unit text of an axis, e.g. "cases reached, of 6"."""
        return self.wording.format(n_cases=n_cases, aggregate=aggregate)


OBJECTIVES = FrozenMap({
    "accessibility": ObjectiveSpec(
        "accessibility", Sense.MAX, 0.0, None, "cases reached", "cases reached, of {n_cases}",
        "the number of (person, task) cases whose plan reached its target"),
    "accommodation": ObjectiveSpec(
        "accommodation", Sense.MAX, 0.0, 1.0, "share accommodated",
        "share of people accommodated (every task reached), 0-1",
        "the share of the population accommodated: people all of whose tasks reached their target"),
    "visibility": ObjectiveSpec(
        "visibility", Sense.MAX, 0.0, 1.0, "share seen", "share of the object seen, 0-1, mean over reached cases",
        "the weighted share of the object's surface the eyes see (in the visual field, not hidden by the "
        "scene or the body), over the motion and the hold, averaged over the reached cases with something to see"),
    "rula": ObjectiveSpec(
        "rula", Sense.MIN, 1.0, 7.0, "score 1-7", "RULA grand score 1-7, {aggregate} over reached cases",
        "the RULA grand score of the held posture, over the cases that reached (McAtamney & Corlett 1993)"),
    "fatigue": ObjectiveSpec(
        "fatigue", Sense.MIN, 0.0, 1.0, "index 0-1", "fatigue index 0-1, {aggregate} over reached cases",
        "1 - the smallest residual capacity of any joint after the motion and the hold, over the cases "
        "that reached (Ma et al. 2009)"),
})

NAMES = tuple(OBJECTIVES)
# A study's objectives when it names none: accommodation is there to choose (it is a function of
# the same reached cases as accessibility, coarser: per person rather than per case).
DEFAULT_OBJECTIVES = ("accessibility", "visibility", "rula", "fatigue")
MAXIMISED = tuple(n for n, spec in OBJECTIVES.items() if spec.maximised)


def spec(name: str) -> ObjectiveSpec:
    """The registry entry of one objective; an unknown name is an InputError listing the known."""
    return OBJECTIVES[check_choice("objective", name, NAMES)]


def signs(names: Sequence[str]) -> np.ndarray:
    """(n_obj,) -1 for a maximised objective, +1 for a minimised one: natural * signs = minimised."""
    return np.array([-1.0 if spec(n).maximised else 1.0 for n in names])


def minimised(names: Sequence[str], F: np.ndarray) -> np.ndarray:
    """Objectives in their natural sense -> all minimised (maximised ones negated); (N, n_obj)."""
    return np.atleast_2d(np.asarray(F, dtype=float)) * signs(names)


def natural(names: Sequence[str], F: np.ndarray) -> np.ndarray:
    """Minimised objectives -> their natural sense; the inverse of :func:`minimised`."""
    return np.asarray(F, dtype=float) * signs(names)


def normalised(names: Sequence[str], F: np.ndarray, n_cases: int) -> np.ndarray:
    """Minimised objectives scaled to [0, 1] by their natural ranges, 0 the best end; (N, n_obj).

    Used for a hypervolume with a fixed reference point, so fronts of one study compare.
    """
    ranges = [spec(n).natural_range(n_cases) for n in names]
    lo = np.array([-r[1] if spec(n).maximised else r[0] for n, r in zip(names, ranges, strict=True)])
    hi = np.array([-r[0] if spec(n).maximised else r[1] for n, r in zip(names, ranges, strict=True)])
    return (np.atleast_2d(F) - lo) / (hi - lo)
