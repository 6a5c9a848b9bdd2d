"""Populations: ordered sets of labelled people (percentile people, boundary manikins, people
sampled from the survey), iterated as mannequins. Figures from the shipped ANSUR II summary
(Gordon et al. 2014, NATICK/TR-15/007); boundary manikins as in IPS IMMA (Brolin, Hogberg &
Hanson 2012); sampled people by the Gaussian copula of :mod:`kinematics.model.ansur_sample`."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from kinematics.errors import InputError, check_choice, check_finite_number, check_int, fail, is_int
from kinematics.frozen import FrozenMap
from kinematics.model import ansur, ansur_sample
from kinematics.model.anthropometry import SEXES, Anthropometry
from kinematics.model.human import POSTURES, Mannequin, mannequin


class KeyMeasure(NamedTuple):
    """A measure a boundary population may vary: its ANSUR II column and where it goes.

    ``target`` is ``"stature_m"``, ``"mass_kg"`` or a name of ``LENGTH_NAMES`` (a ``lengths``
    override of the Anthropometry).
    """

    column: str
    target: str


# Friendly key-measure names -> ANSUR II column (Gordon et al. 2014) and Anthropometry field.
# Only measures the mannequin is built from are offered: a key measure that changed nothing on
# the mannequin would give boundary manikins that differ only on paper (so no "hip_height" or
# "knee_height": kinematics/model/human.py places the hip from ankle height + shank + thigh).
KEY_MEASURES = MappingProxyType({
    "stature": KeyMeasure("stature", "stature_m"),
    "mass": KeyMeasure("weightkg", "mass_kg"),
    "shoulder_elbow": KeyMeasure("acromionradialelength", "upper_arm"),   # acromion to radiale
    "forearm": KeyMeasure("radialestylionlength", "forearm"),             # radiale to stylion
    "hand": KeyMeasure("handlength", "hand"),                             # wrist crease to fingertip
    "acromial_height": KeyMeasure("acromialheight", "shoulder_height"),   # acromion above floor
    "ankle_height": KeyMeasure("lateralmalleolusheight", "ankle_height"),  # lateral malleolus above floor
    "foot_length": KeyMeasure("footlength", "foot_length"),
    "shoulder_width": KeyMeasure("biacromialbreadth", "shoulder_width"),  # between the acromia
})


def _check_label(label) -> str:
    if not isinstance(label, str) or not label:
        raise fail("label", label, "expected a non-empty string")
    return label


_SEX_CODES = MappingProxyType({"F": "female", "M": "male"})


def percentile_codes() -> tuple[str, ...]:
    """The codes :meth:`Population.ansur_percentiles` accepts: "F1" ... "F99", "M1" ... "M99"."""
    ps = ansur.shipped_percentiles()
    return tuple(f"{c}{p}" for c in _SEX_CODES for p in ps)


class Population:
    """An ordered set of labelled people, iterated as mannequins.

    Parameters
    ----------
    members : iterable of (str, Anthropometry), or mapping of str to Anthropometry
        The people, each with a unique non-empty label (e.g. "F5", "B1+").
    posture : {"standing", "seated"}
        The base posture of every mannequin built from this population.
    measures : mapping of str to mapping of str to float, optional
        Per label, the values of the measures the population was built on (e.g. the key
        measures of a boundary population) [m, or kg for "mass"]. Labels left out get an empty
        mapping.

    Notes
    -----
    ``len(pop)``, ``pop[i]`` / ``pop["F5"]`` and ``for m in pop`` work on
    :class:`kinematics.model.human.Mannequin` objects, built from the members on first use and then
    cached. ``pop.members`` and ``pop.member(key)`` give the Anthropometry objects without
    building mannequins. A population pickles without its cache of mannequins.
    """

    def __init__(self, members: Iterable[tuple[str, Anthropometry]] | Mapping[str, Anthropometry], *,
                 posture: str = "standing",
                 measures: Mapping[str, Mapping[str, float]] | None = None) -> None:
        if isinstance(members, Mapping):
            items = list(members.items())
        else:
            try:
                items = list(members)
            except TypeError:
                raise fail("members", members, "expected (label, Anthropometry) pairs") from None
        if not items:
            raise fail("members", items, "a population needs at least one member")
        pairs = []
        for item in items:
            if not (isinstance(item, tuple) and len(item) == 2):
                raise fail("members", item, "expected a (label, Anthropometry) pair")
            label, anth = item
            _check_label(label)
            if not isinstance(anth, Anthropometry):
                raise fail(f"members[{label!r}]", anth, "expected an Anthropometry")
            pairs.append((label, anth))
        labels = [label for label, _ in pairs]
        dupes = sorted({label for label in labels if labels.count(label) > 1})
        if dupes:
            raise fail("labels", dupes, "every label must be unique")
        check_choice("posture", posture, POSTURES)

        given = {} if measures is None else measures
        if not isinstance(given, Mapping):
            raise fail("measures", given, "expected a mapping of label to {measure: value}")
        unknown = [key for key in given if key not in labels]
        if unknown:
            raise fail("measures label", unknown[0], "allowed: " + ", ".join(repr(x) for x in labels))
        frozen = {}
        for label in labels:
            values = given.get(label, {})
            if not isinstance(values, Mapping):
                raise fail(f"measures[{label!r}]", values, "expected a mapping of measure name to value")
            frozen[label] = FrozenMap(
                {str(k): check_finite_number(f"measures[{label!r}][{k!r}]", v) for k, v in values.items()})

        self._members: tuple[tuple[str, Anthropometry], ...] = tuple(pairs)
        self._index = {label: i for i, label in enumerate(labels)}
        self._posture = posture
        self._measures = FrozenMap(frozen)
        self._cache: dict[int, Any] = {}

    # ---- constructors --------------------------------------------------------------------

    @classmethod
    def ansur_percentiles(cls, codes: Iterable[str] | str, posture: str = "standing") -> Population:
        """Percentile people of ANSUR II: stature and mass at a percentile of one sex.

        Parameters
        ----------
        codes : sequence of str
            "F" or "M" and a shipped percentile (1, 5, 10, 25, 50, 75, 90, 95, 99), e.g.
            ``["F5", "F50", "M50", "M95"]``; a single code may be given as a string. The codes
            become the labels.
        posture : {"standing", "seated"}

        Returns
        -------
        Population
            Each member has stature [m] and mass [kg] both at that percentile of that sex in
            the shipped ANSUR II figures (Gordon et al. 2014; e.g. F5 1.525 m, M95 1.870 m),
            and no measured lengths: its segments follow Drillis & Contini from stature.
            ``measures[code]`` holds ``{"stature", "mass"}``.

        Notes
        -----
        Stature and mass are taken at the same percentile, as the usual percentile mannequins
        are; such a person is not the p-th percentile in any other measure, which is why
        :meth:`boundary` exists.
        """
        allowed = percentile_codes()
        if isinstance(codes, str):
            codes = [codes]
        try:
            codes = list(codes)
        except TypeError:
            raise fail("codes", codes, "expected a sequence of codes like ['F5', 'M95']") from None
        if not codes:
            raise fail("codes", codes, "give at least one code; allowed: " + ", ".join(allowed))
        for code in codes:
            check_choice("percentile code", code, allowed)
        dupes = sorted({c for c in codes if codes.count(c) > 1})
        if dupes:
            raise fail("codes", dupes, "every code must be unique")
        check_choice("posture", posture, POSTURES)
        members, measures = [], {}
        for code in codes:
            sex, p = _SEX_CODES[code[0]], int(code[1:])
            stature = ansur.percentile(sex, KEY_MEASURES["stature"].column, p)
            mass = ansur.percentile(sex, KEY_MEASURES["mass"].column, p)
            members.append((code, Anthropometry(stature_m=stature, mass_kg=mass, sex=sex)))
            measures[code] = {"stature": stature, "mass": mass}
        return cls(members, posture=posture, measures=measures)

    @classmethod
    def boundary(cls, measures: Iterable[str], coverage: float = 0.9, sex: str = "male",
                 posture: str = "standing") -> Population:
        """The 2k+1 boundary manikins of a confidence region over k key measures (IPS IMMA).

        The k key measures of one sex are taken as multivariate normal with the shipped ANSUR II
        means, SDs and correlations (Gordon et al. 2014). The region holding ``coverage`` of
        that population is the ellipsoid of Mahalanobis radius ``r = sqrt(chi2.ppf(coverage,
        k))``. The manikins are its centre and the 2k points where its principal axes cross its
        surface, as in the boundary-case method of IPS IMMA (Brolin, Hogberg & Hanson 2012;
        Brolin et al. 2019; Bertilsson, Hogberg & Hanson 2012).

        Parameters
        ----------
        measures : sequence of str
            k >= 1 unique names of :data:`KEY_MEASURES`:

            ==================  ============================  =================================
            name                ANSUR II column               Anthropometry field
            ==================  ============================  =================================
            ``stature``         ``stature``                   ``stature_m``
            ``mass``            ``weightkg``                  ``mass_kg``
            ``shoulder_elbow``  ``acromionradialelength``     ``lengths["upper_arm"]``
            ``forearm``         ``radialestylionlength``      ``lengths["forearm"]``
            ``hand``            ``handlength``                ``lengths["hand"]``
            ``acromial_height`` ``acromialheight``            ``lengths["shoulder_height"]``
            ``ankle_height``    ``lateralmalleolusheight``    ``lengths["ankle_height"]``
            ``foot_length``     ``footlength``                ``lengths["foot_length"]``
            ``shoulder_width``  ``biacromialbreadth``         ``lengths["shoulder_width"]``
            ==================  ============================  =================================
        coverage : float
            Fraction of the (normal) population inside the region, in (0, 1).
        sex : {"female", "male"}
        posture : {"standing", "seated"}

        Returns
        -------
        Population
            Labels "B0" (the centre, all key measures at their means), then "B1+", "B1-",
            "B2+", "B2-", ...: ``B{i}±`` = mean ± r sqrt(lambda_i) v_i along principal axis i,
            axes in decreasing order of variance, each axis signed so that its largest
            component is positive. ``measures[label]`` holds that manikin's key-measure values
            [m, or kg for mass].

        Notes
        -----
        * The principal axes are those of the correlation matrix (the covariance of the
          standardised measures), so they do not depend on the units (a metre and a kilogram
          are not commensurable). Every point still lies at Mahalanobis distance r under the
          full covariance; only which r-points are chosen as axis ends is scale-free.
        * An Anthropometry needs stature and mass. If either is not a key measure, each
          manikin gets the conditional mean of the multivariate normal given its key measures,
          ``mu_u + Sigma_uK Sigma_KK^-1 (x_K - mu_K)`` (the linear regression of that measure
          on the key measures). Lengths that are not key measures follow Drillis & Contini
          from the (key or predicted) stature.
        """
        names = _check_key_measures(measures)
        coverage = check_finite_number("coverage", coverage, low=0.0, low_open=True)
        if coverage >= 1.0:
            raise fail("coverage", coverage, "must be in (0, 1): the fraction of people inside the region")
        check_choice("sex", sex, SEXES)
        check_choice("posture", posture, POSTURES)
        from scipy.stats import chi2  # lazy: scipy.stats is slow to import

        k = len(names)
        predicted = [n for n in ("stature", "mass") if n not in names]
        columns = [KEY_MEASURES[n].column for n in names + predicted]
        mean, sd, corr = ansur.moments(sex, columns)
        r_kk = corr[:k, :k]
        lam, vec = np.linalg.eigh(r_kk)
        if lam.min() <= 1e-9:
            raise fail("measures", names, "their correlation matrix is singular; choose other measures")
        order = np.argsort(lam)[::-1]            # B1 = the axis of most variance
        lam, vec = lam[order], vec[:, order]
        for i in range(k):                       # a fixed sign, so "B1+" means the same every time
            if vec[np.argmax(np.abs(vec[:, i])), i] < 0:
                vec[:, i] = -vec[:, i]
        radius = math.sqrt(chi2.ppf(coverage, k))

        points = [("B0", np.zeros(k))]
        for i in range(k):
            step = radius * math.sqrt(lam[i]) * vec[:, i]
            points += [(f"B{i + 1}+", step), (f"B{i + 1}-", -step)]

        members, values = [], {}
        for label, z_key in points:
            x_key = mean[:k] + sd[:k] * z_key
            # Conditional mean of the rest given the key measures, in standard units.
            z_rest = corr[k:, :k] @ np.linalg.solve(r_kk, z_key)
            x_rest = mean[k:] + sd[k:] * z_rest
            x = dict(zip(names + predicted, np.concatenate([x_key, x_rest]).tolist(), strict=True))
            lengths = {KEY_MEASURES[n].target: x[n] for n in names if n not in ("stature", "mass")}
            try:
                anth = Anthropometry(stature_m=x["stature"], mass_kg=x["mass"], sex=sex, lengths=lengths)
            except InputError as err:
                raise fail("coverage", coverage,
                           f"boundary manikin {label} falls outside the valid body ranges ({err}); "
                           "use a smaller coverage") from None
            members.append((label, anth))
            values[label] = {n: x[n] for n in names}
        return cls(members, posture=posture, measures=values)

    @classmethod
    def sampled(cls, n: int, *, seed: int = 0, share_female: float = 0.5,
                posture: str = "standing") -> Population:
        """n people drawn at random from ANSUR II, every key measure correlated as in the survey.

        Each person's :data:`KEY_MEASURES` (stature, mass and the seven segment measures) are
        drawn together from the shipped figures of their sex (Gordon et al. 2014) by a Gaussian
        copula: normal scores with the survey's correlations, each mapped through that
        measure's shipped percentiles, so the draw keeps the survey's percentiles (skewed mass
        included) and its correlations (:mod:`kinematics.model.ansur_sample` says how, and how
        closely). Every drawn measure reaches the mannequin, as a boundary manikin's key
        measures do (the table of :meth:`boundary`); lengths that are not key measures follow
        Drillis & Contini from the drawn stature.

        Parameters
        ----------
        n : int
            The number of people, >= 1.
        seed : int
            >= 0. The same seed gives the same people; person i depends only on (seed, i and
            their sex), not on n or on the order the mannequins are built in, so the first 20
            of ``sampled(30, seed=1)`` are ``sampled(20, seed=1)`` (for one share_female).
        share_female : float
            The share of women, in [0, 1] (default 0.5). The sexes are not drawn: the first i
            people hold ``floor(i * share_female + 1/2)`` women, so the mix is the one asked
            for, evenly spread (``share_female=0.5``: F, M, F, M, ...).
        posture : {"standing", "seated"}

        Returns
        -------
        Population
            Labels "F-001", "M-002", ...: the sex, then the person's place in the population
            (1-based, at least three digits). ``measures[label]`` holds the drawn value of
            every key measure [m, or kg for mass].
        """
        n = check_int("n", n, low=1)
        seed = check_int("seed", seed, low=0)
        try:
            share_female = check_finite_number("share_female", share_female, low=0.0, high=1.0)
        except InputError:
            raise fail("share_female", share_female, "expected the share of women, a number in [0, 1] "
                                                     "(0.5: half)") from None
        check_choice("posture", posture, POSTURES)
        names = list(KEY_MEASURES)
        who, X = ansur_sample.draw(n, seed, share_female, [KEY_MEASURES[m].column for m in names])
        width = max(3, len(str(n)))
        members, values = [], {}
        for i, (sex, row) in enumerate(zip(who, X.tolist(), strict=True)):
            label = f"{sex[0].upper()}-{i + 1:0{width}d}"
            x = dict(zip(names, row, strict=True))
            lengths = {KEY_MEASURES[m].target: x[m] for m in names if m not in ("stature", "mass")}
            members.append((label, Anthropometry(stature_m=x["stature"], mass_kg=x["mass"], sex=sex,
                                                 lengths=lengths)))
            values[label] = x
        return cls(members, posture=posture, measures=values)

    # ---- access --------------------------------------------------------------------------

    @property
    def labels(self) -> tuple[str, ...]:
        """The labels, in order."""
        return tuple(label for label, _ in self._members)

    @property
    def members(self) -> tuple[Anthropometry, ...]:
        """The Anthropometry of each member, in order."""
        return tuple(anth for _, anth in self._members)

    @property
    def posture(self) -> str:
        """The base posture of the mannequins: "standing" or "seated"."""
        return self._posture

    @property
    def measures(self) -> Mapping[str, Mapping[str, float]]:
        """Per label, the measures the population was built on [m, or kg for "mass"]."""
        return self._measures

    def with_posture(self, posture: str) -> Population:
        """The same people in another base posture."""
        return Population(self._members, posture=posture, measures=self._measures)

    def _position(self, key) -> int:
        if isinstance(key, str):
            if key not in self._index:
                raise fail("label", key, "allowed: " + ", ".join(repr(x) for x in self.labels))
            return self._index[key]
        if not is_int(key):
            raise fail("index", key, "expected an int index or a label")
        i = int(key)
        n = len(self._members)
        if not -n <= i < n:
            raise fail("index", key, f"must be in [{-n}, {n - 1}]")
        return i % n

    def member(self, key: int | str) -> Anthropometry:
        """The Anthropometry of one member, by index or label."""
        return self._members[self._position(key)][1]

    def __len__(self) -> int:
        return len(self._members)

    def __getitem__(self, key: int | str) -> Mannequin:
        """The mannequin of one member, by index or label (built on first use)."""
        i = self._position(key)
        if i not in self._cache:
            label, anth = self._members[i]
            self._cache[i] = mannequin(anth, label=label, posture=self._posture)
        return self._cache[i]

    def __iter__(self) -> Iterator[Mannequin]:
        for i in range(len(self._members)):
            yield self[i]

    def __eq__(self, other) -> bool:
        if not isinstance(other, Population):
            return NotImplemented
        return (self._members == other._members and self._posture == other._posture
                and dict(self._measures) == dict(other._measures))

    __hash__ = None  # type: ignore[assignment]  # equal populations may differ in cache

    def __repr__(self) -> str:
        people = ", ".join(f"{label}: {anth.describe()}" for label, anth in self._members)
        return f"Population(posture={self._posture!r}, [{people}])"

    # ---- pickling: the mannequin cache stays behind (it is rebuilt on first use)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)


def _check_key_measures(measures) -> list[str]:
    """Validate boundary key measures: a non-empty sequence of unique names of KEY_MEASURES."""
    if isinstance(measures, str):
        raise fail("measures", measures, "expected a sequence of names, e.g. ['stature', 'mass']")
    try:
        names = list(measures)
    except TypeError:
        raise fail("measures", measures, "expected a sequence of names, e.g. ['stature', 'mass']") from None
    if not names:
        raise fail("measures", names, "give k >= 1 key measures; allowed: "
                   + ", ".join(repr(n) for n in KEY_MEASURES))
    for name in names:
        check_choice("measure", name, KEY_MEASURES)
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise fail("measures", names, f"duplicated: {', '.join(dupes)}; every measure must be unique")
    return names
