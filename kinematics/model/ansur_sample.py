"""Drawing people from the shipped ANSUR II figures (Gordon et al. 2014): a Gaussian copula.

A sampled person is a vector of k measures of one sex. The shipped summary gives, per sex and
measure, nine percentiles (1 ... 99), the mean and the SD, and the Pearson correlations. Two
ways to draw from it:

* a multivariate normal with those means, SDs and correlations. It keeps the correlations but
  not the marginals where the survey is not normal: mass is skewed (women: p5 51.3 kg, p50
  66.8 kg, p95 87.1 kg, mean 67.8 kg), and the normal would put p5 at 49.7 kg and p50 at the
  mean, off by 1.6 and 1.0 kg, several times the sampling error of a draw of thousands;
* a Gaussian copula (chosen here): z ~ N(0, R) with R the survey's correlations, and each
  measure x_j = Q_j(z_j), Q_j the survey's quantile function of measure j. The percentiles
  are then the survey's at every shipped percentile exactly, skewed mass included, and the
  rank order of people in each measure, hence the dependence, is the multivariate normal's.

Q_j is the shipped percentiles joined piecewise linearly in normal-score space (the knots at
z = Phi^-1(p / 100)), extended past p1 and p99 along the first and last segments. For a normal
measure this is the straight line mean + SD z, so a normal marginal is kept whole. How close
the copula comes to the figures it does not match by construction (measured for cedo, over the
exact N(0, 1) expectation and a draw of 200,000 people per sex, for the nine key measures of
``kinematics.model.population.KEY_MEASURES``): its means are within 0.03 SD and its SDs within
2 % of the survey's; each Q_j is nearly linear (corr(Q_j(Z), Z) >= 0.99), so the Pearson
correlations of the drawn measures are R's within 0.006. That is below the sampling error of a
correlation in a draw of fewer than about 10,000 people of a sex, so R is used as it is (no
NORTA adjustment of R, Cario & Nelson 1997; the shipped correlations are rounded to 4 decimals).

Randomness: person i (0-based) has its own stream ``SeedSequence(seed, spawn_key=(i,))``, so a
person depends on (seed, i, their sex) only: not on n, nor on the order people are built in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.special import ndtri

from kinematics.errors import check_choice, check_finite_number, check_int, fail
from kinematics.model import ansur
from kinematics.model.anthropometry import SEXES


def quantile_knots(sex: str, columns: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """The copula's quantile functions: knots in normal-score space and measure space.

    Returns
    -------
    z : ndarray, shape (P,)
        Phi^-1(p / 100) of the shipped percentiles p (1, 5, ..., 99), increasing.
    x : ndarray, shape (k, P)
        Each measure's shipped percentiles [m, or kg for ``weightkg``].
    """
    check_choice("sex", sex, SEXES)
    table = ansur.load_figures()
    ps = table["percentiles"]
    for column in columns:
        check_choice("measure", column, table["measures"])
    z = ndtri(np.asarray(ps, dtype=np.float64) / 100.0)
    x = np.array([[table[sex]["measures"][c]["percentiles"][f"p{p}"] for p in ps] for c in columns],
                 dtype=np.float64)
    return z, x


def to_measures(z_knots: np.ndarray, x_knots: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Normal scores -> measures through the piecewise-linear quantile functions.

    Parameters
    ----------
    z_knots : (P,) increasing knots; x_knots : (k, P) the measures at the knots
    z : (n, k) normal scores, column j for measure j

    Returns
    -------
    ndarray, shape (n, k)
        Linear between knots, and past the ends along the first and last segments.
    """
    z = np.atleast_2d(np.asarray(z, dtype=np.float64))
    out = np.empty_like(z)
    for j in range(x_knots.shape[0]):
        xs = x_knots[j]
        col = np.interp(z[:, j], z_knots, xs)
        lo, hi = z[:, j] < z_knots[0], z[:, j] > z_knots[-1]
        slope_lo = (xs[1] - xs[0]) / (z_knots[1] - z_knots[0])
        slope_hi = (xs[-1] - xs[-2]) / (z_knots[-1] - z_knots[-2])
        col[lo] = xs[0] + (z[lo, j] - z_knots[0]) * slope_lo
        col[hi] = xs[-1] + (z[hi, j] - z_knots[-1]) * slope_hi
        out[:, j] = col
    return out


def sexes(n: int, share_female: float) -> tuple[str, ...]:
    """The sex of each of n people for a share of women: the first i people hold
    ``floor(i * share_female + 1/2)`` women for every i (women spread evenly, the count exact
    to rounding for the whole population and for every first part of it)."""
    n = check_int("n", n, low=1)
    share = check_finite_number("share_female", share_female, low=0.0, high=1.0)
    women = [math.floor(i * share + 0.5) for i in range(n + 1)]
    return tuple("female" if women[i + 1] > women[i] else "male" for i in range(n))


def normal_scores(n: int, seed: int, k: int) -> np.ndarray:
    """(n, k) independent standard normal scores, person i from ``SeedSequence(seed, spawn_key=(i,))``."""
    n = check_int("n", n, low=1)
    seed = check_int("seed", seed, low=0)
    return np.stack([np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,))).standard_normal(k)
                     for i in range(n)])


def draw(n: int, seed: int, share_female: float, columns: Sequence[str]) -> tuple[tuple[str, ...], np.ndarray]:
    """Draw n people: their sexes and their measures.

    Parameters
    ----------
    n : number of people >= 1; seed : int >= 0
    share_female : the share of women, in [0, 1] (:func:`sexes`)
    columns : the ANSUR II columns to draw (at least one, each once)

    Returns
    -------
    sexes : tuple of "female" / "male", one per person
    X : ndarray, shape (n, k)
        The measures [m, or kg for ``weightkg``], correlated as in the survey (Gaussian copula,
        see the module docstring).
    """
    columns = list(columns)
    if not columns or len(set(columns)) != len(columns):
        raise fail("columns", columns, "expected at least one ANSUR II column, each once")
    who = sexes(n, share_female)
    white = normal_scores(n, seed, len(columns))
    X = np.empty_like(white)
    for sex in SEXES:
        rows = np.array([s == sex for s in who])
        if not rows.any():
            continue
        _, _, corr = ansur.moments(sex, columns)
        chol = np.linalg.cholesky(corr)        # the survey's correlation matrix is positive definite
        z_knots, x_knots = quantile_knots(sex, columns)
        X[rows] = to_measures(z_knots, x_knots, white[rows] @ chol.T)
    return who, X
