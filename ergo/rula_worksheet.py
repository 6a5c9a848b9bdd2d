"""The RULA worksheet: Tables A, B and C, the action levels, and the score bands of each body part.

McAtamney & Corlett 1993, "RULA: a survey method for the investigation of work-related upper
limb disorders", Applied Ergonomics 24(2):91-99, with the UPV / Ergonautas tables (Diego-Mas,
Universidad Politecnica de Valencia). Where the published worksheets differ (the Cornell
worksheet's lower Table A and +-15 deg neutral upper-arm band, the ErgoPlus wording of muscle use
and force, UPV's +1 for a rotated arm), cedo follows McAtamney & Corlett and UPV / ErgoPlus;
``docs/sources.md`` lists each choice.

**Degrees.** Every angle here is in degrees (RULA's bands are) and its name ends in ``_deg``.

**Boundaries.** Each band includes its upper limit and excludes its lower one ("inclusive upper"),
as the worksheet's "0-10, 10-20, 20+" reads naturally; the exact side of every boundary is given in
the score functions' docstrings and tested. The zero boundaries (trunk upright, wrist neutral, neck
extension) use a tolerance of ``NEUTRAL_TOL_DEG`` (1e-6 deg) so that a neutral posture computed
through forward kinematics (an angle of 1e-14 deg) is not scored as flexed or extended.

Every function is vectorised: its arguments broadcast together and scores are int64 arrays.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import check_choice, check_finite_array, fail
from kinematics.frozen import FrozenMap

__all__ = [
    "ACTION_LEVEL_TEXT", "LOAD_MODES", "NEUTRAL_TOL_DEG", "PARTS", "PART_MAX", "TABLE_A", "TABLE_B",
    "TABLE_C", "action_level", "force_score", "legs_score", "lower_arm_score", "muscle_use_score",
    "neck_score", "table_a", "table_b", "table_c", "trunk_score", "upper_arm_score", "wrist_score",
    "wrist_twist_score",
]

LOAD_MODES = ("intermittent", "static", "repeated", "shock")
NEUTRAL_TOL_DEG = 1e-6

# The body parts a designer can change, and the largest score each can take after its adjustments
# (the row/column counts of Tables A and B).
PARTS = ("upper_arm", "lower_arm", "wrist", "wrist_twist", "neck", "trunk", "legs")
PART_MAX = FrozenMap(upper_arm=6, lower_arm=3, wrist=4, wrist_twist=2, neck=6, trunk=6, legs=2)

ACTION_LEVEL_TEXT = FrozenMap({
    1: "grand score 1-2: acceptable if not maintained or repeated for long periods",
    2: "grand score 3-4: investigate further; changes may be needed",
    3: "grand score 5-6: investigate and change soon",
    4: "grand score 7: investigate and change now",
})


# ---------------------------------------------------------------------------------------------
# Table A (McAtamney & Corlett 1993, Table 1; UPV / Ergonautas "Puntuacion grupo A"): posture score
# of group A from (upper arm 1-6, lower arm 1-3, wrist 1-4, wrist twist 1-2), with A(2,2,2,1) = 3.
# Layout as printed: one row per (upper arm, lower arm); columns (wrist 1..4) x (twist 1, 2).
_TABLE_A_PRINTED = np.array([
    # W1     W2     W3     W4
    # T1 T2  T1 T2  T1 T2  T1 T2
    [1, 2,  2, 2,  2, 3,  3, 3],   # UA 1, LA 1
    [2, 2,  2, 2,  3, 3,  3, 3],   # UA 1, LA 2
    [2, 3,  3, 3,  3, 3,  4, 4],   # UA 1, LA 3
    [2, 3,  3, 3,  3, 4,  4, 4],   # UA 2, LA 1
    [3, 3,  3, 3,  3, 4,  4, 4],   # UA 2, LA 2
    [3, 4,  4, 4,  4, 4,  5, 5],   # UA 2, LA 3
    [3, 3,  4, 4,  4, 4,  5, 5],   # UA 3, LA 1
    [3, 4,  4, 4,  4, 4,  5, 5],   # UA 3, LA 2
    [4, 4,  4, 4,  4, 5,  5, 5],   # UA 3, LA 3
    [4, 4,  4, 4,  4, 5,  5, 5],   # UA 4, LA 1
    [4, 4,  4, 4,  4, 5,  5, 5],   # UA 4, LA 2
    [4, 4,  4, 5,  5, 5,  6, 6],   # UA 4, LA 3
    [5, 5,  5, 5,  5, 6,  6, 7],   # UA 5, LA 1
    [5, 6,  6, 6,  6, 7,  7, 7],   # UA 5, LA 2
    [6, 6,  6, 7,  7, 7,  7, 8],   # UA 5, LA 3
    [7, 7,  7, 7,  7, 8,  8, 9],   # UA 6, LA 1
    [8, 8,  8, 8,  8, 9,  9, 9],   # UA 6, LA 2
    [9, 9,  9, 9,  9, 9,  9, 9],   # UA 6, LA 3
], dtype=np.int64)
TABLE_A = _TABLE_A_PRINTED.reshape(6, 3, 4, 2)        # [upper arm, lower arm, wrist, twist] - 1
TABLE_A.setflags(write=False)

# Table B (McAtamney & Corlett 1993, Table 2; UPV / Ergonautas "Puntuacion grupo B"): posture score
# of group B from (neck 1-6, trunk 1-6, legs 1-2).
# Layout as printed: one row per neck score; columns (trunk 1..6) x (legs 1, 2).
_TABLE_B_PRINTED = np.array([
    # T1     T2     T3     T4     T5     T6
    # L1 L2  L1 L2  L1 L2  L1 L2  L1 L2  L1 L2
    [1, 3,  2, 3,  3, 4,  5, 5,  6, 6,  7, 7],   # neck 1
    [2, 3,  2, 3,  4, 5,  5, 5,  6, 7,  7, 7],   # neck 2
    [3, 3,  3, 4,  4, 5,  5, 6,  6, 7,  7, 7],   # neck 3
    [5, 5,  5, 6,  6, 7,  7, 7,  7, 7,  8, 8],   # neck 4
    [7, 7,  7, 7,  7, 8,  8, 8,  8, 8,  8, 8],   # neck 5
    [8, 8,  8, 8,  8, 8,  8, 9,  9, 9,  9, 9],   # neck 6
], dtype=np.int64)
TABLE_B = _TABLE_B_PRINTED.reshape(6, 6, 2)           # [neck, trunk, legs] - 1
TABLE_B.setflags(write=False)

# Table C (McAtamney & Corlett 1993, Fig. 6; UPV / Ergonautas "Puntuacion final"): grand score from
# score C (rows 1..8+, arm and wrist) and score D (columns 1..7+, neck, trunk and legs).
TABLE_C = np.array([
    # D: 1  2  3  4  5  6  7+
    [1, 2, 3, 3, 4, 5, 5],   # C 1
    [2, 2, 3, 4, 4, 5, 5],   # C 2
    [3, 3, 3, 4, 4, 5, 6],   # C 3
    [3, 3, 3, 4, 5, 6, 6],   # C 4
    [4, 4, 4, 5, 6, 7, 7],   # C 5
    [4, 4, 5, 6, 6, 7, 7],   # C 6
    [5, 5, 6, 6, 7, 7, 7],   # C 7
    [5, 5, 6, 7, 7, 7, 7],   # C 8+
], dtype=np.int64)
TABLE_C.setflags(write=False)



# ---------------------------------------------------------------------------------------------
# Checking helpers.

def _broadcast(field: str, *arrays: np.ndarray) -> list[np.ndarray]:
    try:
        return np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in arrays)
        raise fail(field, f"arrays of shapes {shapes}", "the arguments must broadcast together") from None


def _check_scores(field: str, value: Any, low: int, high: int | None) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype == np.bool_ or arr.dtype.kind not in "iu":
        raise fail(field, value, "expected integer scores (int or integer array)")
    arr = arr.astype(np.int64)
    bad = arr < low if high is None else (arr < low) | (arr > high)
    if bad.any():
        allowed = f"integers >= {low}" if high is None else f"integers {low}..{high}"
        raise fail(field, int(arr[bad].flat[0]), f"allowed: {allowed}")
    return arr


def check_flags(field: str, value: Any) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype == np.bool_:
        return arr
    if arr.dtype.kind in "iu" and np.isin(arr, (0, 1)).all():
        return arr.astype(bool)
    raise fail(field, value if arr.size <= 8 else f"array of shape {arr.shape}, dtype {arr.dtype}",
               "expected booleans (True/False or 0/1)")


def _check_angle(field: str, value: Any) -> np.ndarray:
    return check_finite_array(field, value)


def check_load(field: str, value: Any) -> np.ndarray:
    arr = check_finite_array(field, value)
    if (arr < 0).any():
        raise fail(field, float(arr[arr < 0].flat[0]), "loads must be >= 0 kg")
    return arr


def check_modes(field: str, value: Any) -> np.ndarray:
    if isinstance(value, str):
        check_choice(field, value, LOAD_MODES)
        return np.asarray(value)
    arr = np.asarray(value)
    if arr.dtype.kind not in "UO":
        raise fail(field, value, "allowed: " + ", ".join(repr(m) for m in LOAD_MODES))
    ok = np.isin(arr, LOAD_MODES)
    if not ok.all():
        check_choice(field, arr[~ok].flat[0], LOAD_MODES)
    return arr.astype(str)

# ---------------------------------------------------------------------------------------------
# Tables.

def table_a(upper_arm: ArrayLike, lower_arm: ArrayLike, wrist: ArrayLike, wrist_twist: ArrayLike) -> np.ndarray:
    """Posture score A (Table A) from the group-A part scores, vectorised.

    Parameters
    ----------
    upper_arm : int or int array, 1..6
    lower_arm : int or int array, 1..3
    wrist : int or int array, 1..4
    wrist_twist : int or int array, 1..2
        The four arguments broadcast together.

    Returns
    -------
    int64 array of the broadcast shape (0-d for scalar arguments), values 1..9

    Raises
    ------
    InputError
        For a non-integer argument or one outside its range.
    """
    ua = _check_scores("upper_arm", upper_arm, 1, 6)
    la = _check_scores("lower_arm", lower_arm, 1, 3)
    wr = _check_scores("wrist", wrist, 1, 4)
    wt = _check_scores("wrist_twist", wrist_twist, 1, 2)
    return table_a_core(*_broadcast("table_a", ua, la, wr, wt))


def table_b(neck: ArrayLike, trunk: ArrayLike, legs: ArrayLike) -> np.ndarray:
    """Posture score B (Table B) from the group-B part scores, vectorised.

    Parameters
    ----------
    neck : int or int array, 1..6
    trunk : int or int array, 1..6
    legs : int or int array, 1..2

    Returns
    -------
    int64 array of the broadcast shape, values 1..9
    """
    nk = _check_scores("neck", neck, 1, 6)
    tr = _check_scores("trunk", trunk, 1, 6)
    lg = _check_scores("legs", legs, 1, 2)
    return table_b_core(*_broadcast("table_b", nk, tr, lg))


def table_c(score_c: ArrayLike, score_d: ArrayLike) -> np.ndarray:
    """Grand score (Table C) from score C (arm and wrist) and score D (neck, trunk, legs).

    As the worksheet says, C of 8 or more reads row "8+" and D of 7 or more reads column "7+".

    Parameters
    ----------
    score_c : int or int array, >= 1
    score_d : int or int array, >= 1

    Returns
    -------
    int64 array of the broadcast shape, values 1..7
    """
    c = _check_scores("score_c", score_c, 1, None)
    d = _check_scores("score_d", score_d, 1, None)
    return table_c_core(*_broadcast("table_c", c, d))


def action_level(grand: ArrayLike) -> np.ndarray:
    """Action level 1..4 from the grand score 1..7: 1-2 -> 1, 3-4 -> 2, 5-6 -> 3, 7 -> 4.

    The meaning of each level is ``ACTION_LEVEL_TEXT[level]``.
    """
    g = _check_scores("grand", grand, 1, 7)
    return (g + 1) // 2

# ---------------------------------------------------------------------------------------------
# Body-part scores from angles in degrees, with the worksheet's adjustments.

def upper_arm_score(flexion_deg: ArrayLike, shoulder_raised: ArrayLike = False, abducted: ArrayLike = False,
                    supported: ArrayLike = False) -> np.ndarray:
    """Upper-arm score 1..6.

    Base, from the flexion of the upper arm in the sagittal plane [deg], + flexion, - extension:

    ======================  =====
    -20 <= flexion <= 20      1     (-20 and 20 score 1; 20.01 and -20.01 score 2)
    flexion < -20             2     (extension beyond 20)
    20 < flexion <= 45        2     (45 scores 2, 45.01 scores 3)
    45 < flexion <= 90        3     (90 scores 3, 90.01 scores 4)
    flexion > 90              4
    ======================  =====

    Adjustments: +1 if the shoulder is raised, +1 if the upper arm is abducted, -1 if the arm is
    supported or the person is leaning. The result is floored at 1 (a supported arm in the neutral
    band scores 1: Table A has no row 0; the worksheet does not say).

    All arguments broadcast together; angles must be finite.
    """
    f = _check_angle("upper_arm_flexion_deg", flexion_deg)
    raised = check_flags("shoulder_raised", shoulder_raised)
    abd = check_flags("upper_arm_abducted", abducted)
    sup = check_flags("arm_supported", supported)
    return upper_arm_core(*_broadcast("upper_arm_score", f, raised, abd, sup))


def lower_arm_score(flexion_deg: ArrayLike, across_midline: ArrayLike = False,
                    out_to_side: ArrayLike = False) -> np.ndarray:
    """Lower-arm score 1..3.

    Base, from the elbow flexion [deg] (0 = straight arm): 1 for 60 <= flexion <= 100 (60 and 100
    score 1; 59.99 and 100.01 score 2), else 2. +1 if the hand works across the midline of the body
    or out to the side (+1 once, even for both: Table A's lower-arm axis stops at 3, and the paper
    says "across the midline ... or out to the side").
    """
    f = _check_angle("lower_arm_flexion_deg", flexion_deg)
    across = check_flags("arm_across_midline", across_midline)
    out = check_flags("arm_out_to_side", out_to_side)
    return lower_arm_core(*_broadcast("lower_arm_score", f, across, out))


def wrist_score(flexion_deg: ArrayLike, deviated: ArrayLike = False) -> np.ndarray:
    """Wrist score 1..4.

    Base, from the wrist flexion/extension [deg] (sign ignored): 1 when neutral,
    |flexion| <= ``NEUTRAL_TOL_DEG``; 2 for |flexion| <= 15 (15 scores 2); 3 beyond 15 (15.01 scores
    3). +1 if the wrist is deviated (bent from the midline, radial or ulnar).
    """
    f = np.abs(_check_angle("wrist_flexion_deg", flexion_deg))
    dev = check_flags("wrist_deviated", deviated)
    return wrist_core(*_broadcast("wrist_score", f, dev))


def wrist_twist_score(near_end: ArrayLike) -> np.ndarray:
    """Wrist-twist score: 1 when twisted in the mid-range, 2 at or near the end of the range."""
    return (1 + check_flags("wrist_twist_near_end", near_end)).astype(np.int64)


def neck_score(flexion_deg: ArrayLike, twisted: ArrayLike = False, side_bent: ArrayLike = False) -> np.ndarray:
    """Neck score 1..6.

    Base, from the neck flexion relative to the trunk [deg], + flexion, - extension:
    1 for 0 <= flexion <= 10 (10 scores 1, 10.01 scores 2); 2 for 10 < flexion <= 20 (20 scores 2);
    3 beyond 20 (20.01 scores 3); 4 in extension, flexion < -``NEUTRAL_TOL_DEG`` (-0.01 scores 4).
    Adjustments: +1 if twisted, +1 if side-bending.
    """
    f = _check_angle("neck_flexion_deg", flexion_deg)
    tw = check_flags("neck_twisted", twisted)
    sb = check_flags("neck_side_bent", side_bent)
    return neck_core(*_broadcast("neck_score", f, tw, sb))


def trunk_score(flexion_deg: ArrayLike, twisted: ArrayLike = False, side_bent: ArrayLike = False,
                supported_seated: ArrayLike = False) -> np.ndarray:
    """Trunk score 1..6.

    Base, from the trunk's inclination from the vertical in the sagittal plane [deg]: 1 when upright,
    |flexion| <= ``NEUTRAL_TOL_DEG``, and also when seated with the trunk well supported (the
    worksheet's "1 also if trunk is well supported while seated", whatever the angle);
    2 for |flexion| <= 20 (20 scores 2, 20.01 scores 3); 3 for |flexion| <= 60 (60 scores 3);
    4 beyond 60 (60.01 scores 4). RULA does not score trunk extension; cedo scores it by its
    magnitude like flexion. Adjustments: +1 if twisted, +1 if side-bending.
    """
    f = np.abs(_check_angle("trunk_flexion_deg", flexion_deg))
    tw = check_flags("trunk_twisted", twisted)
    sb = check_flags("trunk_side_bent", side_bent)
    seat = check_flags("trunk_supported_seated", supported_seated)
    return trunk_core(*_broadcast("trunk_score", f, tw, sb, seat))


def legs_score(supported: ArrayLike) -> np.ndarray:
    """Legs score: 1 if the legs and feet are supported and the weight is balanced, else 2."""
    return (2 - check_flags("legs_supported", supported)).astype(np.int64)


def muscle_use_score(hold_s: ArrayLike, repetitions_per_min: ArrayLike) -> np.ndarray:
    """Muscle-use score 0 or 1: 1 if the posture is mainly static, held longer than 1 minute
    (hold_s > 60; 60 s scores 0), or repeated more than 4 times a minute (> 4; 4/min scores 0).

    Thresholds as in McAtamney & Corlett (1993) (the ErgoPlus and Cornell worksheets word them
    differently). Arguments broadcast; both must be finite and >= 0.
    """
    h = check_load("hold_s", hold_s)
    r = check_load("repetitions_per_min", repetitions_per_min)
    h, r = _broadcast("muscle_use_score", h, r)
    return ((h > 60.0) | (r > 4.0)).astype(np.int64)


def force_score(load_kg: ArrayLike, mode: ArrayLike) -> np.ndarray:
    """Force/load score 0..3 from the load [kg] and how it is applied.

    ================  =========  =====================  =========
    load_kg           < 2        2 <= load <= 10        > 10
    ================  =========  =====================  =========
    "intermittent"    0          1                      2
    "static"          0          2                      3
    "repeated"        0          2                      3
    "shock"           3          3                      3
    ================  =========  =====================  =========

    (McAtamney & Corlett 1993: 0 for less than 2 kg intermittent; 1 for 2-10 kg intermittent; 2 for
    2-10 kg static or repeated, or more than 10 kg intermittent; 3 for more than 10 kg static or
    repeated, or shocks / forces with a rapid build-up, of any magnitude.) So 2 kg scores as
    2-10 kg, 10 kg as 2-10 kg and 10.01 kg as more than 10 kg. The paper does not list a static or
    repeated load under 2 kg; it scores 0 (its repetition counts in the muscle-use score). A "shock"
    with no load at all (0 kg) scores 0: there is nothing to jolt.

    Parameters
    ----------
    load_kg : float or array, >= 0 [kg]
    mode : str or array of str, one of ``LOAD_MODES``; broadcasts with load_kg

    Returns
    -------
    int64 array of the broadcast shape
    """
    load = check_load("load_kg", load_kg)
    modes = check_modes("load_mode", mode)
    return force_core(*_broadcast("force_score", load, modes))

# ---------------------------------------------------------------------------------------------
# The unchecked cores of the worksheet's functions: their arguments already checked (the
# public functions' checks, or ``ergo.rula.RulaInput``'s) and broadcast together. ``rula.score``
# calls them directly: the checks were most of its time, and the arithmetic is the same.
def table_a_core(ua: np.ndarray, la: np.ndarray, wr: np.ndarray, wt: np.ndarray) -> np.ndarray:
    return TABLE_A[ua - 1, la - 1, wr - 1, wt - 1]


def table_b_core(nk: np.ndarray, tr: np.ndarray, lg: np.ndarray) -> np.ndarray:
    return TABLE_B[nk - 1, tr - 1, lg - 1]


def table_c_core(c: np.ndarray, d: np.ndarray) -> np.ndarray:
    return TABLE_C[np.minimum(c, 8) - 1, np.minimum(d, 7) - 1]


def upper_arm_core(f: np.ndarray, raised: np.ndarray, abd: np.ndarray, sup: np.ndarray) -> np.ndarray:
    # The bands as counts of the bounds passed (the worksheet's 2, 1, 2, 3, 4): the same integers
    # as np.select on finite angles (the cores' inputs are checked), at a fifth of its time.
    base = np.where(f < -20.0, 2, 1) + (f > 20.0) + (f > 45.0) + (f > 90.0)
    return np.maximum(base + raised + abd - sup.astype(np.int64), 1).astype(np.int64)


def lower_arm_core(f: np.ndarray, across: np.ndarray, out: np.ndarray) -> np.ndarray:
    base = np.where((f >= 60.0) & (f <= 100.0), 1, 2)
    return (base + (across | out)).astype(np.int64)


def wrist_core(f_abs: np.ndarray, dev: np.ndarray) -> np.ndarray:
    base = np.where(f_abs > NEUTRAL_TOL_DEG, 2, 1) + (f_abs > 15.0)
    return (base + dev).astype(np.int64)


def neck_core(f: np.ndarray, tw: np.ndarray, sb: np.ndarray) -> np.ndarray:
    base = np.where(f < -NEUTRAL_TOL_DEG, 4, np.where(f > 10.0, 2, 1) + (f > 20.0))
    return (base + tw + sb).astype(np.int64)


def trunk_core(f_abs: np.ndarray, tw: np.ndarray, sb: np.ndarray, seat: np.ndarray) -> np.ndarray:
    base = np.where(seat, 1, np.where(f_abs > NEUTRAL_TOL_DEG, 2, 1) + (f_abs > 20.0) + (f_abs > 60.0))
    return (base + tw + sb).astype(np.int64)


def force_core(load: np.ndarray, modes: np.ndarray) -> np.ndarray:
    if modes.size and not any(modes.strides) and modes.shape == np.shape(load):
        # One mode broadcast over every frame (``RulaInput.unchecked``): its string compared once,
        # not once per element (the string comparisons were most of this function's time).
        mode = str(modes.flat[0])
        sustained, shock = mode in ("static", "repeated"), mode == "shock"
    else:
        sustained, shock = (modes == "static") | (modes == "repeated"), modes == "shock"
    medium = (load >= 2.0) & (load <= 10.0)
    heavy = load > 10.0
    s = np.where(medium, 1, 0) + np.where(heavy, 2, 0) + (sustained & (medium | heavy))
    return np.where(shock & (load > 0.0), 3, s).astype(np.int64)
