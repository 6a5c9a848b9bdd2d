"""How well a point of an object is seen from where it lies in the visual field: weights in [0, 1].

Each surface sample of a sight target (:mod:`ergo.sight`) that the eyes see unoccluded counts
with the product of these factors (every one continuous, so designs are graded, not binary):

* ``eye_rotation_weight``: the angle between the line of sight and the ray to the sample. 1 up
  to the optimum eye rotation (15 deg), falling linearly to 0 at the maximum (35 deg): the
  eye-rotation fields of MIL-STD-1472 (horizontal: display centre within +/-35 deg of the
  straight-ahead line of sight, preferred +/-15 deg). The line of sight itself is the normal one,
  15 deg below the head's horizontal (``kinematics.model.human.LINE_OF_SIGHT_DOWN_DEG``).
* ``facing_weight``: the angle between the ray and the surface's normal (how obliquely the
  surface is seen). 1 up to 45 deg off the normal (the display face at least 45 deg to the line
  of sight, MIL-STD-1472G), falling linearly to 0 seen edge-on (90 deg); 0 from behind.
* for displays only (``SightTarget.display``):

  - ``zone_weight``: the ray's declination below the horizontal through the eyes. 1 inside the
    zone where ISO 9241-5:1998 requires the whole screen: from eye level down to 60 deg below;
    falling linearly to 0 over ``ZONE_FALLOFF_DEG`` (15 deg, cedo's choice) outside it;
  - ``distance_weight``: the visual angle the display's characters subtend at the eye,
    2 atan(h / 2d) for character height h at distance d. 1 from 16 to 24 arcmin (the least
    character height of ISO 9241-3:1992 and the largest of NUREG-0700 for text), rising
    linearly from 0 at 10 arcmin (usable only with high contrast) and falling linearly to 0 at
    45 arcmin (too large for groups of characters): a screen too far and a screen too close
    both lose.

The sources, editions and what could be confirmed are in docs/sources.md (section "Visibility").
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike

# Eye rotation from the normal line of sight without turning the head: optimum 15 deg, maximum
# 35 deg (MIL-STD-1472 visual fields; as restated in NUREG-0700 Rev. 3, 2020, guideline
# 11.3.1.2-2, which cites ANSI/HFES 100 and MIL-STD-1472G). docs/sources.md.
OPTIMUM_EYE_ROTATION_DEG = 15.0
MAXIMUM_EYE_ROTATION_DEG = 35.0
# The display face at least 45 deg to the line of sight (MIL-STD-1472G, as restated in
# NUREG-0700 Rev. 3, 2020, section 11.3); seen edge-on (90 deg off the normal) nothing is read.
FACING_FULL_DEG = 45.0
FACING_ZERO_DEG = 90.0
# The whole screen between horizontal eye level and 60 deg below it (ISO 9241-5:1998, as
# restated by Ankrum 2001, HCI International).
ZONE_TOP_DEG = 0.0
ZONE_BOTTOM_DEG = 60.0
# How far outside that zone the weight reaches 0: cedo's choice, the width of the optimum eye
# rotation (the ISO zone is a requirement, not a gradient).
ZONE_FALLOFF_DEG = 15.0
# Character height as a visual angle [arcmin]: at least 16 (ISO 9241-3:1992, quoted by IBM's
# Healthy Computing guide; NUREG-0700 Rev. 2, 1.3.1-4), at most 24 for text (NUREG-0700 Rev. 2,
# 1.3.1-4); usable down to 10 with high contrast (IBM, as above); not above 45 for groups of
# characters (NUREG-0700 Rev. 2, 1.3.1-4).
CHARACTER_ZERO_LOW_ARCMIN = 10.0
CHARACTER_MIN_ARCMIN = 16.0
CHARACTER_MAX_ARCMIN = 24.0
CHARACTER_ZERO_HIGH_ARCMIN = 45.0


def _ramp(x: np.ndarray, zero: float, one: float) -> np.ndarray:
    """0 at ``zero``, 1 at ``one``, linear between, clipped (either order)."""
    return np.clip((x - zero) / (one - zero), 0.0, 1.0)


def eye_rotation_weight(angle: ArrayLike, *, optimum: float = math.radians(OPTIMUM_EYE_ROTATION_DEG),
                        maximum: float = math.radians(MAXIMUM_EYE_ROTATION_DEG)) -> np.ndarray:
    """1 up to ``optimum``, linear to 0 at ``maximum`` [rad] off the line of sight."""
    a = np.asarray(angle, dtype=float)
    if maximum <= optimum:                       # a hard cone (half_angle at or below the optimum)
        return (a <= maximum).astype(float)
    return _ramp(a, maximum, optimum)


def facing_weight(cos_view: ArrayLike) -> np.ndarray:
    """From the cosine of the angle between the ray back to the eye and the surface normal:
    1 up to 45 deg, linear (in angle) to 0 at 90 deg; 0 from behind."""
    c = np.clip(np.asarray(cos_view, dtype=float), -1.0, 1.0)
    return _ramp(np.degrees(np.arccos(c)), FACING_ZERO_DEG, FACING_FULL_DEG)


def zone_weight(declination: ArrayLike) -> np.ndarray:
    """From the ray's declination below the horizontal [rad] (negative: above eye level)."""
    d = np.degrees(np.asarray(declination, dtype=float))
    above = _ramp(d, ZONE_TOP_DEG - ZONE_FALLOFF_DEG, ZONE_TOP_DEG)
    below = _ramp(d, ZONE_BOTTOM_DEG + ZONE_FALLOFF_DEG, ZONE_BOTTOM_DEG)
    return np.minimum(above, below)


def character_arcmin(distance: ArrayLike, character_height: float) -> np.ndarray:
    """The visual angle [arcmin] of characters ``character_height`` [m] high at ``distance`` [m]."""
    d = np.maximum(np.asarray(distance, dtype=float), 1e-12)
    return np.degrees(2.0 * np.arctan(character_height / (2.0 * d))) * 60.0


def distance_weight(distance: ArrayLike, character_height: float) -> np.ndarray:
    """1 while the characters subtend 16-24 arcmin; 0 below 10 and above 45; linear between."""
    a = character_arcmin(distance, character_height)
    return np.minimum(_ramp(a, CHARACTER_ZERO_LOW_ARCMIN, CHARACTER_MIN_ARCMIN),
                      _ramp(a, CHARACTER_ZERO_HIGH_ARCMIN, CHARACTER_MAX_ARCMIN))


def best_distances(character_height: float) -> tuple[float, float]:
    """The eye-to-display distances [m] with weight 1 (characters at 24 and at 16 arcmin)."""
    def at(arcmin: float) -> float:
        return character_height / (2.0 * math.tan(math.radians(arcmin / 60.0) / 2.0))
    return at(CHARACTER_MAX_ARCMIN), at(CHARACTER_MIN_ARCMIN)


# --------------------------------------------------------------------------- compiled, per sample
@numba.njit(cache=True, nogil=True)
def _ramp1(x, zero, one):  # pragma: no cover - compiled
    return min(max((x - zero) / (one - zero), 0.0), 1.0)


@numba.njit(cache=True, nogil=True)
def _acos_deg(c):  # pragma: no cover - compiled
    return math.degrees(math.acos(min(max(c, -1.0), 1.0)))


@numba.njit(cache=True, nogil=True)
def rays_to(E: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The unit rays D (F, S, 3) and distances dist (F, S) [m] from each eye E (F, 3) to each
    sample P (S, 3): the numpy ``norm`` and division in the same order, so the same bits. A
    sample at the eye gets its offset over 1e-12 as its ray (0 in practice)."""
    F, S = E.shape[0], P.shape[0]
    D = np.empty((F, S, 3))
    dist = np.empty((F, S))
    for f in range(F):
        for s in range(S):
            vx, vy, vz = P[s, 0] - E[f, 0], P[s, 1] - E[f, 1], P[s, 2] - E[f, 2]
            r = math.sqrt(vx * vx + vy * vy + vz * vz)
            m = max(r, 1e-12)
            D[f, s, 0], D[f, s, 1], D[f, s, 2] = vx / m, vy / m, vz / m
            dist[f, s] = r
    return D, dist


@numba.njit(cache=True, nogil=True)
def field_weights(cos_eye: np.ndarray, cos_face: np.ndarray, down: np.ndarray, dist: np.ndarray,  # pragma: no cover
                  display: bool, character_height: float, optimum: float, maximum: float) -> np.ndarray:
    """Each sample's field weight from each eye, in one pass: the product of the numpy weights
    above in the same order (eye rotation, facing, zone, distance), each computed with the same
    operations, so the same bits (``tests/ergo/test_sight.py`` compares them).

    cos_eye (F, S): the cosine of each ray to the line of sight; cos_face (F, S): the cosine
    of the ray back to the eye and the sample's normal, or a (0, 0) array for no normals;
    down (F, S): the ray's downward component; dist (F, S) [m]; display, character_height [m]:
    the zone and viewing distance count; optimum, maximum: the eye rotations [rad] of
    ``eye_rotation_weight``. Returns field (F, S), 0 for a sample at the eye.
    (The cosines come from the caller's numpy einsum: its summation order is its own.)
    A factor of 0.0 ends a sample's product (the rest, finite in [0, 1], keep it 0.0): about
    half of a maintenance case's samples lie outside the cone and need one arc cosine.
    """
    F, S = dist.shape
    field = np.empty((F, S))
    facing = cos_face.shape[0] > 0
    # A cosine this far below the cone's edge is an angle beyond ``maximum`` whatever the
    # rounding of cos and acos (1e-9 against their ulp, ~1e-16): weight 0.0 without the acos.
    outside = math.cos(maximum) - 1e-9
    for f in range(F):
        for s in range(S):
            if cos_eye[f, s] < outside:
                field[f, s] = 0.0
                continue
            a = math.acos(min(max(cos_eye[f, s], -1.0), 1.0))
            if maximum <= optimum:
                w = 1.0 if a <= maximum else 0.0
            else:
                w = _ramp1(a, maximum, optimum)
            if w == 0.0 or dist[f, s] <= 1e-12:      # outside the cone: the other factors,
                field[f, s] = 0.0                    # finite in [0, 1], would leave it 0.0
                continue
            if facing:
                w = w * _ramp1(_acos_deg(cos_face[f, s]), FACING_ZERO_DEG, FACING_FULL_DEG)
            if display and w > 0.0:                  # (seen from behind: 0.0 whatever the zone)
                d = math.degrees(math.asin(min(max(down[f, s], -1.0), 1.0)))
                w = w * min(_ramp1(d, ZONE_TOP_DEG - ZONE_FALLOFF_DEG, ZONE_TOP_DEG),
                            _ramp1(d, ZONE_BOTTOM_DEG + ZONE_FALLOFF_DEG, ZONE_BOTTOM_DEG))
                m = max(dist[f, s], 1e-12)
                arcmin = math.degrees(2.0 * math.atan(character_height / (2.0 * m))) * 60.0
                w = w * min(_ramp1(arcmin, CHARACTER_ZERO_LOW_ARCMIN, CHARACTER_MIN_ARCMIN),
                            _ramp1(arcmin, CHARACTER_ZERO_HIGH_ARCMIN, CHARACTER_MAX_ARCMIN))
            field[f, s] = w
    return field
