"""Decision aids over a study's results: which objectives conflict, and what the front designs
that everyone reaches have in common.

* :func:`objective_correlations`: Spearman rank correlations between every pair of objectives,
  over the archive (every evaluated design that did not fail) and over the front; the sentences
  (:func:`conflict_sentence`, :func:`constant_sentences`) are about the front, where the
  designer chooses: the most conflicting pair there, and the objectives constant there. They are
  stated as "better with better": each objective is turned so that larger is better (a
  minimised one, RULA or fatigue, negated) before ranking, so +1 means two objectives improve
  together and a negative value is always a conflict, whatever the objectives' senses.
* :func:`everyone_reaches`, :func:`front_spans`, :func:`span_lines`: the range each design
  variable spans over the front designs where every (person, task) case reached, in the
  variable's unit, for the report and the command line.
* :func:`select_designs`, :func:`ideal_distance`, :func:`labels_by_design`: the designs worth a
  picture (the knee and the extremes), which the report, the plots and the viewers show.

Selected designs (``select_designs``), all taken from the front:

* ``best_<objective>``: the front design best on that objective; ties are broken by the
  distance to the ideal point (below), then by the lower design index;
* ``knee``: among the front designs with the front's best accessibility, the one nearest the
  ideal point in the normalised objective space. Each objective is scaled over the front so
  that the best front value is 0 and the worst is 1 (an objective constant over the front is
  0 for every design); the knee minimises the Euclidean norm of that vector (ties: the lower
  design index). It is the best compromise when every objective's span over the front counts
  as much as any other's, but never one where fewer people reach than could: a trade of reach
  for posture is the designer's call, shown by the extremes, not a default. Accessibility is
  the objective when the study has it, else the number of reached cases in the breakdowns
  (``moo.search.results.reach_counts``).

Ranks are averaged over ties (as ``scipy.stats.rankdata``'s default), and a correlation is
the Pearson correlation of the ranks; it is NaN where an objective is constant over the rows
or there are fewer than :data:`MIN_ROWS` of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ergo.objectives import signs

from ..search.faults import FAILED_VIOLATION
from ..search.indicators import minimised, n_cases
from ..search.results import StudyResult, reach_counts
from ..space import Variable, VariableKind
from ..study import Study
from ..summary import StudySummary
from .display import value_text
from .style import format_value

MIN_ROWS = 3            # below this a rank correlation says nothing (two points are always +-1)


# --------------------------------------------------------------------------- rank correlation
def ranks(values: np.ndarray) -> np.ndarray:
    """(N,) the ranks 1..N of some values, ties given the mean of the ranks they share."""
    v = np.asarray(values, dtype=float).ravel()
    order = np.argsort(v, kind="stable")
    ordered = v[order]
    starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    ends = np.r_[starts[1:], len(v)]
    out = np.empty(len(v))
    out[order] = np.repeat((starts + ends + 1) / 2.0, ends - starts)     # mean of ranks starts+1 .. ends
    return out


def spearman_matrix(A: np.ndarray) -> np.ndarray:
    """(k, k) Spearman rank correlations between the columns of A (N, k); NaN where a column
    is constant or N < MIN_ROWS."""
    A = np.asarray(A, dtype=float).reshape(len(A), -1)
    k = A.shape[1]
    if len(A) < MIN_ROWS:
        return np.full((k, k), np.nan)
    R = np.column_stack([ranks(A[:, j]) for j in range(k)])
    R -= R.mean(axis=0)
    norm = np.sqrt((R ** 2).sum(axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        C = (R.T @ R) / np.outer(norm, norm)
    C[~np.isfinite(C)] = np.nan
    return np.clip(C, -1.0, 1.0)


def valid_rows(result: StudyResult) -> np.ndarray:
    """(E,) bool: the designs that were evaluated, not failed (a failed design carries the
    worst objectives and ``FAILED_VIOLATION``, which say nothing about the design)."""
    G = np.asarray(result.G, dtype=float).reshape(len(result.X), -1)
    F = np.asarray(result.F, dtype=float)
    return np.all(G < FAILED_VIOLATION, axis=1) & np.all(np.isfinite(F), axis=1)


def better_up(study: Study | StudySummary, F: np.ndarray) -> np.ndarray:
    """Objectives in their natural sense -> each larger-is-better (minimised ones negated)."""
    return np.asarray(F, dtype=float) * -signs(study.objectives)


@dataclass(frozen=True)
class ObjectiveCorrelations:
    """Spearman rank correlations between the objectives, "better with better".

    objectives : tuple of names; archive, front : (n_obj, n_obj) over every evaluated design
    that did not fail and over the front's designs; n_archive, n_front : their row counts
    """

    objectives: tuple
    archive: np.ndarray
    front: np.ndarray
    n_archive: int
    n_front: int

    def pairs(self) -> list[tuple[str, str, float, float]]:
        """[(a, b, rho over the archive, rho over the front)] for every pair, in study order."""
        n = len(self.objectives)
        return [(self.objectives[i], self.objectives[j], float(self.archive[i, j]), float(self.front[i, j]))
                for i in range(n) for j in range(i + 1, n)]

    def most_conflicting(self) -> tuple[str, str, float, float] | None:
        """The pair with the most negative correlation over the front, where the designer
        chooses (over the archive only when no pair's is defined on the front); None when no
        pair has one."""
        on_front = [p for p in self.pairs() if np.isfinite(p[3])]
        if on_front:
            return min(on_front, key=lambda p: p[3])
        known = [p for p in self.pairs() if np.isfinite(p[2])]
        return min(known, key=lambda p: p[2]) if known else None


def objective_correlations(result: StudyResult) -> ObjectiveCorrelations:
    """The objectives' rank correlations over the archive and over the front (module docstring)."""
    valid = valid_rows(result)
    good = better_up(result.study, result.F)
    on_front = np.zeros(len(result.X), dtype=bool)
    on_front[np.asarray(result.front, dtype=int)] = True
    archive, front = good[valid], good[valid & on_front]
    return ObjectiveCorrelations(objectives=tuple(result.study.objectives), archive=spearman_matrix(archive),
                                 front=spearman_matrix(front), n_archive=len(archive), n_front=len(front))


def rho_text(rho: float) -> str:
    """"+0.42", "\u22120.80" or "\u2014" (undefined)."""
    return "\u2014" if not np.isfinite(rho) else f"{rho:+.2f}".replace("-", "\u2212")


def conflict_sentence(corr: ObjectiveCorrelations) -> str:
    """One sentence naming the most conflicting pair of objectives (or saying none conflicts)."""
    pair = corr.most_conflicting()
    if pair is None:
        return (f"No correlation between objectives is defined: {corr.n_archive} evaluated designs, "
                f"{corr.n_front} on the front (at least {MIN_ROWS} designs with varying objectives are needed).")
    a, b, over_all, over_front = pair
    on_front = np.isfinite(over_front)
    where = (f"{rho_text(over_front)} over the {corr.n_front} front designs, {rho_text(over_all)} over the "
             f"{corr.n_archive} evaluated designs") if on_front else (
        f"{rho_text(over_all)} over the {corr.n_archive} evaluated designs; undefined over the {corr.n_front} front "
        "designs")
    lead = over_front if on_front else over_all
    scope = "on the front" if on_front else "over the evaluated designs"
    if lead < 0:
        return (f"The most conflicting objectives {scope} are {a} and {b} (\u03c1 {where}): a design better on "
                "one tends to be worse on the other.")
    return (f"No pair of objectives conflicts {scope}: the lowest correlation, {a} and {b}, is \u03c1 {where}, so "
            "a design better on one tends to be no worse on the other.")


def constant_objectives(result: StudyResult) -> list[tuple[str, float, str]]:
    """[(objective, its value, why)] of the objectives that take one value on every front design
    (failed ones left out): they rank none of them. ``why`` names the cause where it is known
    (the reach constraint fixes accessibility and accommodation when everyone must reach)."""
    front = np.array([int(i) for i in result.front], dtype=int)
    front = front[valid_rows(result)[front]] if len(front) else front
    if len(front) < 2:
        return []
    study = result.study
    F = np.asarray(result.F, dtype=float)[front]
    everyone = getattr(study, "reach_constraint", None) == "everyone"
    out = []
    for k, o in enumerate(study.objectives):
        if not np.all(F[:, k] == F[0, k]):
            continue
        value = float(F[0, k])
        why = "it does not vary among them"
        if everyone and o == "accessibility" and value == n_cases(study):
            why = (f"the reach constraint (reach_constraint='everyone') fixes it: every front design reaches all "
                   f"{n_cases(study)} (person, task) cases")
        elif everyone and o == "accommodation" and value == 1.0:
            why = "the reach constraint (reach_constraint='everyone') fixes it: every front design fits everyone"
        out.append((o, value, why))
    return out


def constant_sentences(result: StudyResult) -> list[str]:
    """One sentence per objective constant on the front (:func:`constant_objectives`)."""
    return [f"{o} is constant on the front ({format_value(v)} for all {len(result.front)} designs): {why}, so it "
            "ranks none of them; the other objectives decide." for o, v, why in constant_objectives(result)]


# --------------------------------------------------------------------------- spans that fit everyone
def everyone_reaches(result: StudyResult) -> np.ndarray | None:
    """(E,) bool: the designs where every (person, task) case reached (the constraint
    ``EVERYONE_REACHES``); None when reach is unknown (``moo.search.results.reach_counts``)."""
    reached = reach_counts(result)
    if reached is None:
        return None
    return (reached >= n_cases(result.study) - 1e-9) & valid_rows(result)


@dataclass(frozen=True)
class VariableSpan:
    """What one variable takes over some designs: ``values`` (decoded, one per design) and
    ``text``, e.g. "desk_height 0.68\u20130.72 m" or "side left or right"."""

    variable: Variable
    values: tuple

    @property
    def text(self) -> str:
        v = self.variable
        if v.kind is VariableKind.CHOICE:
            used = [str(c) for c in v.choices if c in self.values]
            words = used[0] if len(used) == 1 else ", ".join(used[:-1]) + " or " + used[-1]
            return f"{v.name} {words}"
        lo, hi = min(self.values), max(self.values)
        dash = "\u2013" if lo >= 0 else " to "          # "-0.2\u20130.1" reads as a subtraction
        a, b = value_text(v, lo, unit=False), value_text(v, hi, unit=False)     # rounded as a designer builds
        span = a if a == b else f"{a}{dash}{b}"
        return f"{v.name} {span} {v.unit}".rstrip()


def front_spans(result: StudyResult) -> list[VariableSpan]:
    """Per design variable, its span over the front designs that everyone reaches; [] when
    there is none."""
    fits = everyone_reaches(result)
    if fits is None:
        return []
    rows = [int(i) for i in result.front if fits[int(i)]]
    if not rows:
        return []
    return [VariableSpan(v, tuple(result.designs[i][v.name] for i in rows)) for v in result.study.space.variables]


def people_text(study: Study | StudySummary) -> str:
    """"F5 to M95", "F5 and M95" or "F5": who "everyone" is, by the population's labels."""
    labels = [str(m.label) for m in study.members]
    if len(labels) == 1:
        return labels[0]
    if len(labels) == 2:
        return f"{labels[0]} and {labels[1]}"
    return f"{labels[0]} to {labels[-1]}, {len(labels)} people"


def span_lines(result: StudyResult) -> list[str]:
    """The lines that say what the front designs everyone reaches span: a count, then one line
    per variable ("desk_height 0.68\u20130.72 m: the span of the front designs everyone (F5 to M95)
    reaches"), which is what those designs take, not a recommendation,
    or one plain line when no front design lets everyone reach."""
    study = result.study
    fits = everyone_reaches(result)
    who = people_text(study)
    if fits is None:
        return ["whether everyone reaches is unknown: no accessibility objective and no breakdown per case"]
    front = [int(i) for i in result.front]
    mine = [i for i in front if fits[i]]
    if not mine:
        reached = reach_counts(result)
        best = max((reached[i] for i in front), default=0.0)
        return [f"no front design lets everyone ({who}) reach: the best reaches {best:g} of {n_cases(study)} "
                "(person, task) cases"]
    lines = [f"{len(mine)} of {len(front)} front designs let everyone ({who}) reach every task; the span of each "
             "variable across them (the values these designs take, not a recommended range: the other variables "
             "change with it from design to design):"]
    lines += [f"{s.text}: the span of the front designs everyone ({who}) reaches" for s in front_spans(result)]
    return lines


# --------------------------------------------------------------------------- selection
def ideal_distance(result: StudyResult) -> np.ndarray:
    """(len(front),) distance of each front design to the ideal point, objectives scaled over
    the front to 0 (best) .. 1 (worst); see the module docstring."""
    front = np.asarray(result.front, dtype=int)
    if len(front) == 0:
        return np.zeros(0)
    Fm = minimised(result.study, result.F[front])
    lo, hi = Fm.min(axis=0), Fm.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return np.linalg.norm((Fm - lo) / span, axis=1)


def select_designs(result: StudyResult) -> dict[str, int]:
    """The designs worth a picture: {"knee": index, "best_<objective>": index, ...}.

    Indices are rows of ``result.X``, all on the front; several labels may name one design.
    The knee (taken among the front designs with the front's best accessibility) comes first,
    then the extremes in the study's objective order.
    """
    front = np.asarray(result.front, dtype=int)
    if len(front) == 0:
        return {}
    d = ideal_distance(result)
    reach = reach_counts(result)
    eligible = np.ones(len(front), dtype=bool) if reach is None else reach[front] == reach[front].max()
    knee = np.flatnonzero(eligible)[int(np.argmin(d[eligible]))]
    out = {"knee": int(front[knee])}
    Fm = minimised(result.study, result.F[front])
    for k, o in enumerate(result.study.objectives):
        order = np.lexsort((front, d, Fm[:, k]))       # best on o, then nearest the ideal, then lowest index
        out[f"best_{o}"] = int(front[order[0]])
    return out


def labels_by_design(selected: dict) -> dict:
    """{design index: [labels]} from ``select_designs``' {label: index}, labels in their order."""
    out: dict = {}
    for label, index in selected.items():
        out.setdefault(index, []).append(label)
    return out
