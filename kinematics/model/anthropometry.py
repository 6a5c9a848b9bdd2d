"""Body dimensions from stature, mass and sex: segment lengths, masses, centres of mass, girths.

Segment lengths and landmark heights: Drillis & Contini 1966, via Winter 2009, Fig. 4.1.
Segment masses and centres of mass: de Leva 1996, Table 4. Capsule radii: ANSUR II (Gordon et
al. 2014), scaled by the Rohrer index so heavier people of a stature are wider. The hand's
breadth and thickness: ANSUR II medians as fractions of stature. Populations of
people live in :mod:`kinematics.model.population`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from kinematics.errors import check_choice, check_finite_number
from kinematics.frozen import FrozenMap

SEXES = ("female", "male")

# Drillis & Contini (1966) via Winter (2009) Fig. 4.1: lengths and heights as fractions of stature.
DRILLIS_CONTINI = MappingProxyType({
    "upper_arm": 0.186,        # shoulder joint to elbow joint
    "forearm": 0.146,          # elbow joint to wrist joint
    "hand": 0.108,             # wrist joint to fingertip
    "thigh": 0.245,            # hip joint to knee joint
    "shank": 0.246,            # knee joint to ankle joint
    "ankle_height": 0.039,     # ankle joint above the floor
    "foot_length": 0.152,
    "head": 0.130,             # chin to vertex
    "shoulder_width": 0.259,   # between the shoulder joints
    "hip_width": 0.191,        # between the hip joints
    "hip_height": 0.530,
    "knee_height": 0.285,
    "shoulder_height": 0.818,
    "chin_height": 0.870,
    "eye_height": 0.936,
})

# The hand's breadth and thickness as fractions of stature, (female, male): the ANSUR II median
# over subjects (Gordon et al. 2014) of handbreadth / stature, and of t / stature where t is the
# thickness of a stadium (a rectangle with half-disc ends) of the measured hand circumference C
# and breadth B: C = 2 (B - t) + pi t, so t = (C - 2 B) / (pi - 2) (26.3 / 31.5 mm median; the
# survey measures no thickness). Both are measured around the metacarpals.
HAND_RATIO = MappingProxyType({
    "hand_breadth": (0.0480, 0.0502),
    "hand_thickness": (0.0161, 0.0177),
})

# The names a user may override with measured lengths [m].
LENGTH_NAMES = tuple(DRILLIS_CONTINI) + tuple(HAND_RATIO)

SEGMENTS = ("head", "trunk", "upper_arm", "forearm", "hand", "thigh", "shank", "foot")

# de Leva (1996) Table 4: segment mass as % of body mass, (female, male).
DE_LEVA_MASS_PERCENT = MappingProxyType({
    "head": (6.68, 6.94),
    "trunk": (42.57, 43.46),
    "upper_arm": (2.55, 2.71),
    "forearm": (1.38, 1.62),
    "hand": (0.56, 0.61),
    "thigh": (14.78, 14.16),
    "shank": (4.81, 4.33),
    "foot": (1.29, 1.37),
})

# de Leva (1996) Table 4: centre of mass as % of segment length from the origin landmark,
# (female, male). Origins: head from the vertex, trunk from suprasternale, limbs from the
# proximal joint, hand from the wrist, foot from the heel.
DE_LEVA_COM_PERCENT = MappingProxyType({
    "head": (58.94, 59.76),
    "trunk": (41.51, 44.86),
    "upper_arm": (57.54, 57.72),
    "forearm": (45.59, 45.74),
    "hand": (74.74, 79.00),
    "thigh": (36.12, 40.95),
    "shank": (44.16, 44.59),
    "foot": (40.14, 44.15),
})

# Capsule radius / stature, (female, male): the ANSUR II median over subjects of measure /
# stature (Gordon et al. 2014), for
# head: head breadth / 2; torso: chest depth / 2; upper arm: flexed biceps circumference / 2pi;
# lower arm: flexed forearm circumference / 2pi; thigh: mean of thigh and lower-thigh
# circumferences / 2pi; shank: calf circumference / 2pi.
RADIUS_RATIO = MappingProxyType({
    "head": (0.0453, 0.0439),
    "torso": (0.0754, 0.0723),
    "upper_arm": (0.0297, 0.0324),
    "lower_arm": (0.0257, 0.0281),
    "thigh": (0.0495, 0.0469),
    "shank": (0.0363, 0.0355),
})

# Rohrer index mass / stature^3 [kg/m^3] of the ANSUR II median woman and man (Gordon et al.
# 2014: median stature 1626 / 1755 mm, median mass 66.8 / 84.6 kg).
ROHRER_REFERENCE = (66.8 / 1.626**3, 84.6 / 1.755**3)


@dataclass(frozen=True)
class Anthropometry:
    """The body measures a mannequin is built from.

    Parameters
    ----------
    stature_m : float
        Standing height [m], in (0.5, 2.5].
    mass_kg : float
        Body mass [kg], in (10, 300].
    sex : {"female", "male"}
        Chooses the de Leva mass table and the ANSUR II girths.
    lengths : mapping of str to float, optional
        Measured lengths [m] that replace the Drillis & Contini estimate, keyed by a name of
        ``LENGTH_NAMES`` (e.g. ``{"upper_arm": 0.34}``).
    """

    stature_m: float
    mass_kg: float
    sex: str
    lengths: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "stature_m",
                           check_finite_number("stature_m", self.stature_m, low=0.5, high=2.5, low_open=True))
        object.__setattr__(self, "mass_kg",
                           check_finite_number("mass_kg", self.mass_kg, low=10.0, high=300.0, low_open=True))
        check_choice("sex", self.sex, SEXES)
        overrides = {}
        for key, value in dict(self.lengths).items():
            check_choice("lengths key", key, LENGTH_NAMES)
            overrides[key] = check_finite_number(f"lengths[{key!r}]", value, low=0.0, low_open=True)
        object.__setattr__(self, "lengths", FrozenMap(overrides))

    @property
    def _sex_index(self) -> int:
        return SEXES.index(self.sex)

    def length(self, name: str) -> float:
        """A segment length, landmark height or hand size [m]: the measured value if given, else
        Drillis & Contini's fraction of stature (the hand's breadth and thickness: ``HAND_RATIO``)."""
        check_choice("length name", name, LENGTH_NAMES)
        if name in self.lengths:
            return self.lengths[name]
        if name in HAND_RATIO:
            return HAND_RATIO[name][self._sex_index] * self.stature_m
        return DRILLIS_CONTINI[name] * self.stature_m

    def segment_mass(self, segment: str) -> float:
        """Mass of one segment [kg] (de Leva 1996, by sex)."""
        check_choice("segment", segment, SEGMENTS)
        return DE_LEVA_MASS_PERCENT[segment][self._sex_index] / 100.0 * self.mass_kg

    def com_fraction(self, segment: str) -> float:
        """Centre of mass as a fraction of segment length from its origin landmark (de Leva)."""
        check_choice("segment", segment, SEGMENTS)
        return DE_LEVA_COM_PERCENT[segment][self._sex_index] / 100.0

    def radius(self, part: str) -> float:
        """Capsule radius of a body part [m]: ANSUR II girth ratio, scaled by build."""
        check_choice("body part", part, tuple(RADIUS_RATIO))
        rohrer = self.mass_kg / self.stature_m**3
        build = math.sqrt(rohrer / ROHRER_REFERENCE[self._sex_index])
        return RADIUS_RATIO[part][self._sex_index] * self.stature_m * build

    def describe(self) -> str:
        return f"{self.sex} {self.stature_m * 1000:.0f} mm {self.mass_kg:.1f} kg"
