"""How a design is shown to a designer, the same in the report, ``cedo view`` and the command line.

* Its number: the archive's id (``StudyResult.number``), "design 108".
* Its values rounded to what a designer can build (:func:`rounded_design`): a length to the
  millimetre, an angle to a tenth of a degree, by the variable's unit (:data:`STEPS`); a
  variable without a known unit keeps 4 significant digits. ``front.csv`` keeps full precision.
* Whether the rounded values still give the design's scores (:func:`rounded_check`): the
  rounded design evaluated again with the study seed. It may not reproduce (a value moved by
  half a millimetre is another design, planned from its own random numbers), and the display
  says so.
* The bounds its values sit on (:func:`bounds_hit`): within :data:`BOUND_SHARE` of the
  variable's range of a bound, a sign that the range may be too narrow.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..search.results import StudyResult
from ..space import DesignSpace, Variable, VariableKind
from ..study import Study
from .again import objectives_again

# The step a designer builds to, by unit: a millimetre, a tenth of a degree.
STEPS = {"m": 0.001, "mm": 1.0, "cm": 0.1, "deg": 0.1, "°": 0.1, "rad": 0.001, "s": 0.1, "kg": 0.1}
BOUND_SHARE = 0.005     # a value within 0.5 % of its variable's range of a bound sits on that bound
TOLERANCE = 0.01        # a rounded design reproduces when each objective is within 1 % (a count: equal)


def step(variable: Variable) -> float | None:
    """The step variable's values are rounded to; None: 4 significant digits (unknown unit)."""
    return STEPS.get(variable.unit.strip())


def _decimals(s: float) -> int:
    return max(0, -math.floor(math.log10(s) + 1e-9))


def rounded_value(variable: Variable, value: object) -> object:
    """One value rounded to the variable's step (integers and choices as they are)."""
    if variable.kind is not VariableKind.REAL or not isinstance(value, (int, float, np.integer, np.floating)):
        return value                # an integer, a choice, or whatever a received folder holds, as it is
    v = float(value)
    s = step(variable)
    if s is None:
        r = float(f"{v:.4g}")
    else:
        r = round(round(v / s) * s, _decimals(s))
    return min(max(r, variable.low), variable.high)


def value_text(variable: Variable, value: object, *, unit: bool = True) -> str:
    """A value as a designer reads it: rounded, with its unit ("0.600 m", "12.5 deg")."""
    v = rounded_value(variable, value)
    if variable.kind is VariableKind.REAL and isinstance(v, float):
        s = step(variable)
        text = f"{v:.4g}" if s is None else f"{v:.{_decimals(s)}f}"
    else:
        text = str(v)
    return f"{text} {variable.unit}" if unit and variable.unit else text


def rounded_design(space: DesignSpace, design: Mapping) -> dict:
    """{name: value} of a design, each real value rounded to its variable's step."""
    return {v.name: rounded_value(v, design[v.name]) for v in space.variables}


def design_text(space: DesignSpace, design: Mapping, sep: str = ", ") -> str:
    """"desk_height = 0.600 m, screen_tilt = 12.5 deg": a design rounded, one line."""
    return sep.join(f"{v.name} = {value_text(v, design[v.name])}" for v in space.variables)


def short_name(name: str) -> str:
    """A column header that fits a narrow panel: "screen_distance" -> "sd", "rula" -> "rula"."""
    words = [w for w in name.split("_") if w]
    return "".join(w[0] for w in words) if len(words) > 1 else name[:5]


def objective_text(value: float) -> str:
    """An objective's value to 3 significant digits (a count as an integer)."""
    v = float(value)
    return str(int(v)) if v == round(v) and abs(v) < 1e6 else f"{v:.3g}"


def objectives_text(objectives: Sequence[str], values: Sequence[float], sep: str = ", ") -> str:
    return sep.join(f"{o} {objective_text(v)}" for o, v in zip(objectives, values, strict=True))


# --------------------------------------------------------------------------- bounds
@dataclass(frozen=True)
class BoundHit:
    """A front design's variable on one of its bounds."""

    number: int          # the design's number (the archive's id)
    variable: Variable
    side: str            # "lower" or "upper"

    @property
    def bound(self) -> float:
        return self.variable.low if self.side == "lower" else self.variable.high


def bounds_hit(result: StudyResult, share: float = BOUND_SHARE) -> list[BoundHit]:
    """The (front design, variable) pairs whose value is within ``share`` of the variable's
    range of a bound (real and integer variables; choices have none), by design number."""
    out = []
    for i in sorted(int(i) for i in result.front):
        for v in result.study.space.variables:
            value = result.designs[i][v.name]
            if v.kind is VariableKind.CHOICE or not isinstance(value, (int, float, np.integer, np.floating)):
                continue
            value, margin = float(value), share * (v.high - v.low)
            for side, bound in (("lower", v.low), ("upper", v.high)):
                if abs(value - bound) <= margin:
                    out.append(BoundHit(result.number(i), v, side))
    return sorted(out, key=lambda h: (h.variable.name, h.side, h.number))


def bound_lines(result: StudyResult, share: float = BOUND_SHARE) -> list[str]:
    """One line per (variable, bound) that front designs sit on: "desk_height is at its lower
    bound 0.600 m in 5 of 13 front designs (#3, #8, ...): widen the range to see past it"."""
    groups: dict = {}
    for h in bounds_hit(result, share):
        groups.setdefault((h.variable.name, h.side), []).append(h)
    n = len(result.front)
    lines = []
    for hits in groups.values():
        v, side = hits[0].variable, hits[0].side
        numbers = ", ".join(f"#{h.number}" for h in hits[:8]) + (", ..." if len(hits) > 8 else "")
        lines.append(f"{v.name} is at its {side} bound {value_text(v, hits[0].bound)} (within {share:.1%} of its "
                     f"range) in {len(hits)} of {n} front designs ({numbers}): the best value may lie beyond it")
    return lines


def bound_marks(result: StudyResult, index: int, share: float = BOUND_SHARE) -> dict:
    """{variable name: "lower" or "upper"} of one design's values on a bound."""
    number = result.number(index)
    return {h.variable.name: h.side for h in bounds_hit(result, share) if h.number == number}


# --------------------------------------------------------------------------- the rounded design
@dataclass(frozen=True)
class RoundedCheck:
    """A design rounded and evaluated again: ``design`` (the rounded values), ``values`` (its
    objectives, study order) and ``reproduces`` (every objective within :data:`TOLERANCE`)."""

    design: dict
    objectives: tuple
    values: tuple
    original: tuple

    @property
    def reproduces(self) -> bool:
        return all(_close(a, b) for a, b in zip(self.values, self.original, strict=True))

    @property
    def text(self) -> str:
        """"rounded values re-evaluated: accessibility 6, rula 3.2 (reproduces the design's
        scores)" or "... does not reproduce: accessibility 5 instead of 6"."""
        got = objectives_text(self.objectives, self.values)
        if self.reproduces:
            return f"the rounded values, evaluated again: {got} (they reproduce the design's scores)"
        differ = ", ".join(f"{o} {objective_text(a)} instead of {objective_text(b)}"
                           for o, a, b in zip(self.objectives, self.values, self.original, strict=True)
                           if not _close(a, b))
        return (f"the rounded values, evaluated again: {got}; they do NOT reproduce the design's scores ({differ}): "
                "build to the full-precision values in front.csv, or check the rounded design")



def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=TOLERANCE, abs_tol=1e-9)


def rounded_job(study: Study, result: StudyResult, index: int) -> tuple[np.ndarray, int]:
    """(x, seed) of design ``index`` rounded (:func:`rounded_design`), the run's seed."""
    return study.space.encode(rounded_design(study.space, result.designs[index])), result.seed


def rounded_check(study: Study, result: StudyResult, index: int) -> RoundedCheck:
    """Design ``index`` of ``result`` rounded (:func:`rounded_design`) and evaluated again with
    the run's seed (``moo.study.evaluate_design``; ``moo.report.again``), beside its own objectives."""
    design = rounded_design(study.space, result.designs[index])
    (values,) = objectives_again(study, [rounded_job(study, result, index)], n_jobs=1)
    return RoundedCheck(design=design, objectives=tuple(study.objectives), values=values,
                        original=tuple(float(v) for v in np.asarray(result.F[index], dtype=float)))

