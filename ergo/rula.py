"""RULA, the Rapid Upper Limb Assessment, of a trajectory: both arms, every frame, vectorised.

McAtamney & Corlett 1993, "RULA: a survey method for the investigation of work-related upper
limb disorders", Applied Ergonomics 24(2):91-99, with the full worksheet: both arms scored (the
larger grand score wins), every posture adjustment, muscle use and force/load for group A (arm
and wrist) and group B (neck, trunk and legs), Tables A, B and C, and the four action levels.
The worksheet itself (tables, bands, action levels) is :mod:`ergo.rula_worksheet`, re-exported
here.

**Degrees.** cedo is SI throughout (radians); RULA is the one place where degrees appear,
because its bands are defined in degrees. Every angle argument and field is in degrees and its
name ends in ``_deg``; callers convert with ``numpy.degrees``.

**Shapes.** Frames F; arm items are (2, F) arrays, row 0 the right arm, row 1 the left
(``SIDES``, the order of ``kinematics.model.Side``); group-B items are (F,). Scores are int64
arrays; nothing loops in Python over F.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinematics.errors import check_finite_array, fail, frozen_array
from kinematics.frozen import FrozenMap
from kinematics.model import Side

from .rula_worksheet import (
    ACTION_LEVEL_TEXT,
    LOAD_MODES,
    NEUTRAL_TOL_DEG,
    PART_MAX,
    PARTS,
    TABLE_A,
    TABLE_B,
    TABLE_C,
    action_level,
    check_flags,
    check_load,
    check_modes,
    force_core,
    force_score,
    legs_score,
    lower_arm_core,
    lower_arm_score,
    muscle_use_score,
    neck_core,
    neck_score,
    table_a,
    table_a_core,
    table_b,
    table_b_core,
    table_c,
    table_c_core,
    trunk_core,
    trunk_score,
    upper_arm_core,
    upper_arm_score,
    wrist_core,
    wrist_score,
    wrist_twist_score,
)

__all__ = [
    "ACTION_LEVEL_TEXT", "LOAD_MODES", "NEUTRAL_TOL_DEG", "PARTS", "PART_MAX", "SIDES",
    "TABLE_A", "TABLE_B", "TABLE_C",
    "RulaInput", "RulaResult", "RulaWorstFrame",
    "action_level", "force_score", "legs_score", "lower_arm_score", "muscle_use_score",
    "neck_score", "score", "side_index", "table_a", "table_b", "table_c", "trunk_score",
    "upper_arm_score", "worst_frame", "wrist_score", "wrist_twist_score",
]

# The rows of the (2, F) arm arrays, in the order of kinematics.model.Side: right, left.
SIDES = tuple(s.value for s in Side)
_ROWS = tuple(Side)


def side_index(side: Side | str) -> int:
    """The row of a side in the (2, F) arm arrays: 0 for Side.RIGHT / "right", 1 for Side.LEFT / "left"."""
    return _ROWS.index(Side.parse("side", side))


# ---------------------------------------------------------------------------------------------
# The assessment of a trajectory.

@dataclass(frozen=True, eq=False)
class RulaInput:
    """What RULA needs over F frames. Angles in DEGREES (the one degree boundary in cedo).

    Arm items are (2, F), row 0 the right arm, row 1 the left; body items are (F,). Every item but
    the five angle arrays is optional and may be given as anything that broadcasts to its shape
    (a scalar, an (F,) array for both arms, ...). Stored arrays are read-only copies.

    upper_arm_flexion_deg : (2, F), upper arm in the trunk's sagittal plane, + flexion, - extension
    lower_arm_flexion_deg : (2, F), elbow flexion, 0 = straight
    wrist_flexion_deg : (2, F), + flexion, - extension
    neck_flexion_deg : (F,), relative to the trunk, + flexion, - extension
    trunk_flexion_deg : (F,), the trunk axis from the vertical, + flexion
    shoulder_raised, upper_arm_abducted, arm_supported : (2, F) bool, upper-arm adjustments
        (arm_supported: the arm is supported or the person is leaning, -1)
    arm_across_midline, arm_out_to_side : (2, F) bool, lower-arm adjustment (+1 if either)
    wrist_deviated : (2, F) bool; wrist_twist_near_end : (2, F) bool (False: mid-range)
    neck_twisted, neck_side_bent, trunk_twisted, trunk_side_bent : (F,) bool
    trunk_supported_seated : (F,) bool, seated with the trunk well supported (trunk base 1)
    legs_supported : (F,) bool, default True: legs and feet supported, weight balanced
    arm_muscle_use : (2, F) bool, the arm's posture is mainly static (> 1 min) or repeated (> 4/min)
    arm_load_kg : (2, F) float >= 0, the load borne by each hand [kg]
    arm_load_mode : (2, F) str, one of ``LOAD_MODES``, default "intermittent"
    body_muscle_use : (F,) bool; default None: True where either arm's muscle use is
    body_load_kg : (F,) float >= 0, the load borne by neck, trunk and legs [kg]; default None: the
        sum of the two hands' loads
    body_load_mode : (F,) str; default None: the more demanding of the two arms' modes per frame
        (intermittent < static = repeated < shock)
    """

    upper_arm_flexion_deg: np.ndarray
    lower_arm_flexion_deg: np.ndarray
    wrist_flexion_deg: np.ndarray
    neck_flexion_deg: np.ndarray
    trunk_flexion_deg: np.ndarray
    shoulder_raised: Any = False
    upper_arm_abducted: Any = False
    arm_supported: Any = False
    arm_across_midline: Any = False
    arm_out_to_side: Any = False
    wrist_deviated: Any = False
    wrist_twist_near_end: Any = False
    neck_twisted: Any = False
    neck_side_bent: Any = False
    trunk_twisted: Any = False
    trunk_side_bent: Any = False
    trunk_supported_seated: Any = False
    legs_supported: Any = True
    arm_muscle_use: Any = False
    arm_load_kg: Any = 0.0
    arm_load_mode: Any = "intermittent"
    body_muscle_use: Any = None
    body_load_kg: Any = None
    body_load_mode: Any = None

    def __post_init__(self) -> None:
        ua = check_finite_array("upper_arm_flexion_deg", self.upper_arm_flexion_deg, (2, None))
        F = ua.shape[1]
        if F < 1:
            raise fail("upper_arm_flexion_deg", f"array of shape {ua.shape}", "expected at least one frame")
        arm, body = (2, F), (F,)

        def put(name: str, value: np.ndarray) -> None:
            # a copy owns its memory: broadcast views cannot be frozen alone
            object.__setattr__(self, name, frozen_array(value))

        def shaped(name: str, value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
            try:
                return np.broadcast_to(value, shape)
            except ValueError:
                want = "(" + ", ".join(str(s) for s in shape) + ")"
                raise fail(name, f"array of shape {np.shape(value)}",
                           f"expected shape {want} or one that broadcasts to it") from None

        put("upper_arm_flexion_deg", ua)
        for name in ("lower_arm_flexion_deg", "wrist_flexion_deg"):
            put(name, check_finite_array(name, getattr(self, name), arm))
        for name in ("neck_flexion_deg", "trunk_flexion_deg"):
            put(name, check_finite_array(name, getattr(self, name), body))
        for name in ("shoulder_raised", "upper_arm_abducted", "arm_supported", "arm_across_midline",
                     "arm_out_to_side", "wrist_deviated", "wrist_twist_near_end", "arm_muscle_use"):
            put(name, shaped(name, check_flags(name, getattr(self, name)), arm))
        for name in ("neck_twisted", "neck_side_bent", "trunk_twisted", "trunk_side_bent",
                     "trunk_supported_seated", "legs_supported"):
            put(name, shaped(name, check_flags(name, getattr(self, name)), body))
        put("arm_load_kg", shaped("arm_load_kg", check_load("arm_load_kg", self.arm_load_kg), arm))
        put("arm_load_mode",
            shaped("arm_load_mode", check_modes("arm_load_mode", self.arm_load_mode), arm))

        # Group B's muscle use and load default to the arms': the trunk carries what the hands hold.
        if self.body_muscle_use is None:
            put("body_muscle_use", self.arm_muscle_use.any(axis=0))
        else:
            put("body_muscle_use",
                shaped("body_muscle_use", check_flags("body_muscle_use", self.body_muscle_use), body))
        if self.body_load_kg is None:
            put("body_load_kg", self.arm_load_kg.sum(axis=0))
        else:
            put("body_load_kg",
                shaped("body_load_kg", check_load("body_load_kg", self.body_load_kg), body))
        if self.body_load_mode is None:
            m = self.arm_load_mode
            rank = np.select([m == "shock", (m == "static") | (m == "repeated")], [2, 1], default=0)
            put("body_load_mode", m[np.argmax(rank, axis=0), np.arange(F)])
        else:
            put("body_load_mode",
                shaped("body_load_mode", check_modes("body_load_mode", self.body_load_mode), body))

    @property
    def n_frames(self) -> int:
        return int(self.upper_arm_flexion_deg.shape[1])

    @classmethod
    def unchecked(cls, arm_load_mode: str, **fields: np.ndarray) -> RulaInput:
        """A RulaInput from items its caller built to their shapes and types, without
        ``__post_init__``'s checks and read-only copies (``ergo.evaluate`` builds one per case
        from a Posture: those were most of its RULA time). Every field but ``arm_supported``
        (False) and the body's muscle use, load and mode (the arms', as ``__post_init__``
        defaults them) is given: arm items (2, F), body items (F,), finite float angles and
        loads >= 0, bool flags; ``arm_load_mode`` one of ``LOAD_MODES`` for every frame.
        Internal: the public constructor is the checked one."""
        inp = object.__new__(cls)
        for name, value in fields.items():
            object.__setattr__(inp, name, value)
        F = inp.upper_arm_flexion_deg.shape[1]
        object.__setattr__(inp, "arm_supported", np.zeros((2, F), dtype=bool))
        object.__setattr__(inp, "arm_load_mode", np.broadcast_to(np.asarray(arm_load_mode), (2, F)))
        object.__setattr__(inp, "body_muscle_use", inp.arm_muscle_use.any(axis=0))
        object.__setattr__(inp, "body_load_kg", inp.arm_load_kg.sum(axis=0))
        object.__setattr__(inp, "body_load_mode", np.broadcast_to(np.asarray(arm_load_mode), (F,)))
        return inp


@dataclass(frozen=True, eq=False)
class RulaResult:
    """RULA over F frames; every array is int64 and read-only.

    grand : (F,), the grand score 1..7 of the worse arm (the larger of ``grand_by_side``)
    action_level : (F,), 1..4 (``ACTION_LEVEL_TEXT``)
    arm : (F,), the arm whose grand score is reported: 0 right, 1 left (``SIDES``); on a tie, right
    grand_by_side : (2, F), Table C of each arm's score C with score D
    upper_arm, lower_arm, wrist, wrist_twist, table_a : (2, F), part scores and posture score A
    arm_muscle, arm_force : (2, F), muscle-use 0/1 and force/load 0..3 of group A
    score_c : (2, F), table_a + arm_muscle + arm_force (not clamped; Table C reads 8+ as 8)
    neck, trunk, legs, table_b : (F,), part scores and posture score B
    body_muscle, body_force : (F,), muscle-use and force/load of group B
    score_d : (F,), table_b + body_muscle + body_force (not clamped; Table C reads 7+ as 7)
    """

    grand: np.ndarray
    action_level: np.ndarray
    arm: np.ndarray
    grand_by_side: np.ndarray
    upper_arm: np.ndarray
    lower_arm: np.ndarray
    wrist: np.ndarray
    wrist_twist: np.ndarray
    table_a: np.ndarray
    arm_muscle: np.ndarray
    arm_force: np.ndarray
    score_c: np.ndarray
    neck: np.ndarray
    trunk: np.ndarray
    legs: np.ndarray
    table_b: np.ndarray
    body_muscle: np.ndarray
    body_force: np.ndarray
    score_d: np.ndarray

    @property
    def n_frames(self) -> int:
        return int(self.grand.shape[0])

    @property
    def arm_side(self) -> np.ndarray:
        """(F,) str, "right" or "left": the arm whose grand score is reported."""
        return np.asarray(SIDES)[self.arm]

    def for_side(self, side: Side | str) -> FrozenMap:
        """One arm's (F,) arrays: upper_arm, lower_arm, wrist, wrist_twist, table_a, arm_muscle,
        arm_force, score_c, grand. Raises InputError for a side other than "right" or "left"."""
        s = side_index(side)
        names = ("upper_arm", "lower_arm", "wrist", "wrist_twist", "table_a", "arm_muscle",
                 "arm_force", "score_c")
        out = {n: getattr(self, n)[s] for n in names}
        out["grand"] = self.grand_by_side[s]
        return FrozenMap(out)


def score(inp: RulaInput) -> RulaResult:
    """Score every frame of a trajectory, both arms, and keep the worse arm per frame.

    Parameters
    ----------
    inp : RulaInput, over F frames

    Returns
    -------
    RulaResult, over the same F frames
    """
    if not isinstance(inp, RulaInput):
        raise fail("inp", inp, "expected an ergo.rula.RulaInput")
    return RulaResult(**{k: _frozen_int(v) for k, v in score_fields(inp).items()})


def score_fields(inp: RulaInput) -> dict:
    """:func:`score`'s fields {name: fresh int64 array}, not yet frozen (``ergo.evaluate`` reads
    the grand scores and the final frame of each, and builds no result of every frame)."""
    # The worksheet's unchecked cores: RulaInput has checked and broadcast every field.
    ua = upper_arm_core(inp.upper_arm_flexion_deg, inp.shoulder_raised, inp.upper_arm_abducted, inp.arm_supported)
    la = lower_arm_core(inp.lower_arm_flexion_deg, inp.arm_across_midline, inp.arm_out_to_side)
    wr = wrist_core(np.abs(inp.wrist_flexion_deg), inp.wrist_deviated)
    wt = (1 + inp.wrist_twist_near_end).astype(np.int64)
    ta = table_a_core(ua, la, wr, wt)
    arm_muscle = inp.arm_muscle_use.astype(np.int64)
    arm_force = force_core(inp.arm_load_kg, inp.arm_load_mode)
    sc = ta + arm_muscle + arm_force

    nk = neck_core(inp.neck_flexion_deg, inp.neck_twisted, inp.neck_side_bent)
    tr = trunk_core(np.abs(inp.trunk_flexion_deg), inp.trunk_twisted, inp.trunk_side_bent, inp.trunk_supported_seated)
    lg = (2 - inp.legs_supported).astype(np.int64)
    tb = table_b_core(nk, tr, lg)
    body_muscle = inp.body_muscle_use.astype(np.int64)
    body_force = force_core(inp.body_load_kg, inp.body_load_mode)
    sd = tb + body_muscle + body_force

    by_side = table_c_core(sc, sd[None, :])
    arm = np.argmax(by_side, axis=0)                    # the first maximum: right on a tie
    grand = by_side.max(axis=0)
    return dict(grand=grand, action_level=(grand + 1) // 2, arm=arm.astype(np.int64),
                grand_by_side=by_side, upper_arm=ua, lower_arm=la, wrist=wr, wrist_twist=wt,
                table_a=ta, arm_muscle=arm_muscle, arm_force=arm_force, score_c=sc, neck=nk,
                trunk=tr, legs=lg, table_b=tb, body_muscle=body_muscle, body_force=body_force,
                score_d=sd)


def _frozen_int(v: np.ndarray) -> np.ndarray:
    """``v`` as a read-only int64 array: frozen in place when ``score`` made it (a fresh int64
    array owning its memory, seen by no one else), else a frozen copy. The copies of the
    nineteen fields were a third of ``score``'s time."""
    if type(v) is np.ndarray and v.dtype == np.int64 and v.base is None and v.flags.writeable:
        v.setflags(write=False)
        return v
    return frozen_array(v, np.int64)


@dataclass(frozen=True)
class RulaWorstFrame:
    """The worst frame of a trajectory and what drove its score.

    frame : index of the first frame with the highest grand score (of the arm considered)
    side : the arm: "right" or "left"
    grand, action_level : the grand score there and its action level
    parts : the seven part scores at that frame and side (``PARTS``)
    driver : the body part that drove the score (see ``worst_frame``)
    driver_score, driver_max : its score and the largest score it can take (``PART_MAX``)
    reduction : how much the grand score would drop were the driver neutral (score 1)
    load_reduction : how much it would drop with no muscle-use or force/load score (both groups);
        > reduction says the task's load, not a posture, is the first thing to change
    """

    frame: int
    side: str
    grand: int
    action_level: int
    parts: FrozenMap
    driver: str
    driver_score: int
    driver_max: int
    reduction: int
    load_reduction: int


def worst_frame(result: RulaResult, side: Side | str | None = None) -> RulaWorstFrame:
    """The highest grand score over the trajectory, where it occurs and the body part behind it.

    The frame is the first one with the highest grand score: of the worse arm per frame when
    ``side`` is None, else of the given arm ("right" or "left").

    The body part that drove the score is the one whose improvement would lower that arm's grand
    score the most: each of the seven parts (``PARTS``) is set to its neutral score 1 in turn, the
    rest (and muscle use and force) kept, and Tables A, B, C re-read. Ties, including the case
    where no single part lowers the score, go to the part whose score is highest relative to its
    range, (score - 1) / (PART_MAX - 1), then to the first in ``PARTS`` (arm before body, proximal
    before distal). A designer reading "driver=trunk, reduction=3" learns that an upright trunk
    alone would take three points off.

    Raises
    ------
    InputError
        For a result that is not a RulaResult, or an unknown side.
    """
    if not isinstance(result, RulaResult):
        raise fail("result", result, "expected an ergo.rula.RulaResult")
    if side is None:
        f = int(np.argmax(result.grand))
        s = int(result.arm[f])
    else:
        s = side_index(side)
        f = int(np.argmax(result.grand_by_side[s]))
    parts = {"upper_arm": result.upper_arm[s, f], "lower_arm": result.lower_arm[s, f],
             "wrist": result.wrist[s, f], "wrist_twist": result.wrist_twist[s, f],
             "neck": result.neck[f], "trunk": result.trunk[f], "legs": result.legs[f]}
    parts = {k: int(v) for k, v in parts.items()}
    load_a = int(result.arm_muscle[s, f] + result.arm_force[s, f])
    load_b = int(result.body_muscle[f] + result.body_force[f])
    grand = int(result.grand_by_side[s, f])

    def regrade(p: dict[str, int], la: int, lb: int) -> int:
        # Tables A, B, C read directly: the part scores come from a RulaResult (in range) or are
        # the neutral 1, so table_a/b/c's checks (most of this function's time) are not needed.
        a = int(TABLE_A[p["upper_arm"] - 1, p["lower_arm"] - 1, p["wrist"] - 1, p["wrist_twist"] - 1])
        b = int(TABLE_B[p["neck"] - 1, p["trunk"] - 1, p["legs"] - 1])
        return int(TABLE_C[min(a + la, 8) - 1, min(b + lb, 7) - 1])

    def rank(name: str) -> tuple[int, float, int]:
        reduction = grand - regrade({**parts, name: 1}, load_a, load_b)
        severity = (parts[name] - 1) / (PART_MAX[name] - 1)
        return (reduction, severity, -PARTS.index(name))

    ranks = {name: rank(name) for name in PARTS}            # each part regraded once
    driver = max(PARTS, key=ranks.__getitem__)
    return RulaWorstFrame(
        frame=f, side=SIDES[s], grand=grand, action_level=int(action_level(grand)),
        parts=FrozenMap(parts), driver=driver, driver_score=parts[driver],
        driver_max=int(PART_MAX[driver]), reduction=ranks[driver][0],
        load_reduction=grand - regrade(parts, 0, 0))
