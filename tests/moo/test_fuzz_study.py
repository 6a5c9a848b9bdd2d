"""Study definitions under fuzzing: Variable, DesignSpace, Task, Study, PlannerSettings and
EvaluationSettings given wrong types, NaN, inf, negative, empty, huge, unknown or duplicated
values. Each either builds an object that keeps its documented promises, or raises an InputError
whose message names the field; never another exception. Each bug the fuzzer found keeps a plain
regression test with its minimal input below.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ergo.evaluate import EvaluationSettings
from ergo.sight import ScreenFace, Surface
from kinematics.errors import InputError
from kinematics.model import planar_robot
from kinematics.planning import PlannerSettings
from moo.space import DesignSpace, Variable, VariableKind
from moo.study import POSTURES, Study, Task
from tests.fuzzing import FUZZ, time_limit
from tests.moo.small_study import part_scene

NASTY = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 3), st.sampled_from([10**400, -10**400, 2**63, -1, 0]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([float("nan"), float("inf"), -float("inf"),
                                                                    1e308, -1e308, -0.0, 5e-324]),
    st.text(max_size=4), st.sampled_from(["", " ", "nan", "inf", "default", "real", "choice", "tip", "é", "1"]),
    st.binary(max_size=3), st.complex_numbers(max_magnitude=3),
    st.lists(st.one_of(st.integers(-2, 30), st.text(max_size=3), st.floats()), max_size=4),
    st.lists(st.integers(0, 3), max_size=4).map(tuple), st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.sampled_from([np.array([1.0, 2.0]), np.array([]), np.zeros((3,)), np.array([np.nan, 0, 0]), np.float64("nan"),
                     np.int64(3), np.array("x"), object(), print, ("a", "a"), (1, 1.0), [[1, 2, 3]]]),
)


def _maybe(valid):
    return st.one_of(valid, NASTY)


def _names_a_field(exc: InputError, tokens) -> bool:
    """Whether the message's ``field=value`` part names one of the fields."""
    head = str(exc).split("=", 1)[0]
    return "=" in str(exc) and any(t in head for t in tokens)


def _build(cls, kwargs, tokens):
    """cls(**kwargs), or None after an InputError naming one of ``tokens``."""
    try:
        with time_limit(5.0):
            return cls(**kwargs)
    except InputError as exc:
        assert _names_a_field(exc, tokens), f"{cls.__name__}: the message names no field: {exc}"
        return None


def _kwargs(data, fields: dict) -> dict:
    return {k: data.draw(_maybe(v), label=k) for k, v in fields.items() if data.draw(st.booleans(), label=f"give {k}")}


# ---------------------------------------------------------------------- Variable and DesignSpace
VARIABLE = {"name": st.sampled_from(["a", "desk_height", "b2"]), "low": st.floats(-2, 2), "high": st.floats(-2, 3),
            "kind": st.sampled_from(["real", "integer", "choice", VariableKind.REAL]),
            "choices": st.lists(st.sampled_from(["oak", "pine", 1, 2.5, True]), min_size=0, max_size=4).map(tuple),
            "unit": st.sampled_from(["m", "deg", ""])}
VARIABLE_TOKENS = ("variable name", ".kind", ".choices", ".low", ".high", "bounds", ".unit")


def _check_variable(v: Variable) -> None:
    assert isinstance(v.kind, VariableKind) and isinstance(v.unit, str)
    assert isinstance(v.low, float) and isinstance(v.high, float) and math.isfinite(v.low) and v.low < v.high
    if v.kind is VariableKind.CHOICE:
        json.dumps(list(v.choices))                       # the archive and study.json store them
        for i, c in enumerate(v.choices):
            assert v.encode(v.decode(float(i))) == float(i)
            assert str(c) not in [str(o) for o in v.choices[:i]]     # the CLI reads choices by their text


@FUZZ
@given(data=st.data())
def test_variable_and_space_under_fuzzing(data):
    kw = _kwargs(data, VARIABLE)
    kw.setdefault("name", "a")
    v = _build(Variable, kw, VARIABLE_TOKENS)
    if v is None:
        return
    _check_variable(v)
    others = data.draw(st.lists(st.sampled_from([v, Variable("b"), Variable("a", 0, 5, kind="integer"), 3, "x", None]),
                                max_size=3), label="more variables")
    space = _build(DesignSpace, {"variables": [v, *others]}, ("variables", "variable names"))
    if space is None:
        return
    x = space.centre()
    assert np.array_equal(space.encode(space.decode(x)), x)
    assert space.grid(2).shape[1] == len(space)


@FUZZ
@given(variables=NASTY)
def test_design_space_of_anything(variables):
    _build(DesignSpace, {"variables": variables}, ("variables", "variable names"))


# ---------------------------------------------------------------------- Task
POINT = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(tuple)
TASK = {"name": st.sampled_from(["pick", "look"]), "effector": st.sampled_from(["tip", "right_hand", "eyes"]),
        "target": st.one_of(st.just("part"), POINT), "gaze": st.one_of(st.none(), st.just("part"), POINT),
        "load_kg": st.floats(0, 20), "hold_s": st.floats(0, 100), "active": st.one_of(
            st.none(), st.just(("right_arm",)), st.lists(st.integers(0, 2), min_size=1, max_size=3).map(tuple)),
        "posture": st.sampled_from(POSTURES), "gaze_weight": st.floats(0.01, 1),
        "sight": st.one_of(st.none(), st.just(ScreenFace("part")), st.just(Surface("part", samples=8)))}
TASK_TOKENS = ("task name", "effector", ".target", ".gaze", ".load_kg", ".hold_s", ".active", ".posture", "gaze_weight",
               ".sight")


def _is_point_or_name(ref) -> bool:
    if isinstance(ref, str):
        return bool(ref)
    p = np.asarray(ref)
    return p.shape == (3,) and np.issubdtype(p.dtype, np.floating) and bool(np.all(np.isfinite(p)))


@FUZZ
@given(data=st.data())
def test_task_under_fuzzing(data):
    kw = _kwargs(data, TASK)
    kw.setdefault("name", "pick")
    kw.setdefault("effector", "tip")
    kw.setdefault("target", "part")
    t = _build(Task, kw, TASK_TOKENS)
    if t is None:
        return
    assert isinstance(t.name, str) and t.name and isinstance(t.effector, str) and t.effector
    assert t.posture in POSTURES
    assert t.target is None or _is_point_or_name(t.target)
    assert t.gaze is None or _is_point_or_name(t.gaze)
    assert t.active is None or (isinstance(t.active, tuple) and t.active and (
        all(isinstance(a, str) and a for a in t.active) or all(type(a) is int and a >= 0 for a in t.active)))
    for f in ("load_kg", "hold_s", "gaze_weight"):
        assert isinstance(getattr(t, f), float) and math.isfinite(getattr(t, f))


# ---------------------------------------------------------------------- PlannerSettings, EvaluationSettings
PLANNER = {"step": st.floats(0.01, 0.2), "eps": st.floats(0.001, 0.05),
           "max_steps": st.one_of(st.none(), st.integers(0, 5000)),
           "max_interventions": st.integers(0, 60), "motion_resolution": st.one_of(st.none(), st.floats(0.01, 0.1)),
           "escape": st.one_of(st.none(), st.floats(0, 0.01)), "max_seconds": st.one_of(st.none(), st.floats(1, 60)),
           "max_nodes": st.one_of(st.none(), st.integers(1, 5000))}
EVALUATION = {"half_angle": st.floats(0.1, 1.0), "optimum_angle": st.floats(0.0, 1.0),
              "self_occlusion": st.booleans(), "step_time_s": st.floats(0.01, 1), "static_after_s": st.floats(0, 100),
              "flag_threshold_deg": st.floats(0, 30), "abducted_threshold_deg": st.floats(0, 30),
              "seated_trunk_supported": st.booleans(), "recovery_R": st.floats(0, 1),
              "aggregate": st.sampled_from(["mean", "worst"]), "rrr_link_mass_kg": st.floats(0.1, 5),
              "rrr_strength_nm": st.floats(1, 50), "rrr_k_per_s": st.floats(0.001, 0.1),
              "rrr_eye": st.one_of(st.none(), POINT)}


@FUZZ
@given(data=st.data())
def test_planner_settings_under_fuzzing(data):
    s = _build(PlannerSettings, _kwargs(data, PLANNER), tuple(PLANNER))
    if s is None:
        return
    for f in ("step", "eps"):
        assert isinstance(getattr(s, f), float) and math.isfinite(getattr(s, f)) and getattr(s, f) > 0
    for f in ("max_steps", "max_interventions", "max_nodes"):      # max_steps, max_nodes: None scales them
        value = getattr(s, f)
        assert (value is None and f != "max_interventions") or (
            isinstance(value, (int, np.integer)) and not isinstance(value, bool))
    for f in ("motion_resolution", "escape", "max_seconds"):
        assert getattr(s, f) is None or (isinstance(getattr(s, f), float) and math.isfinite(getattr(s, f)))


@FUZZ
@given(data=st.data())
def test_evaluation_settings_under_fuzzing(data):
    s = _build(EvaluationSettings, _kwargs(data, EVALUATION), tuple(EVALUATION))
    if s is None:
        return
    for f, _ in EVALUATION.items():
        value = getattr(s, f)
        if f in ("seated_trunk_supported", "self_occlusion"):
            assert isinstance(value, bool)
        elif f == "aggregate":
            assert value in ("mean", "worst")
        elif f == "rrr_eye":
            assert value is None or (len(value) == 3 and all(math.isfinite(c) for c in value))
        else:
            assert isinstance(value, float) and math.isfinite(value)


# ---------------------------------------------------------------------- Study
ROBOT = planar_robot((0.2, 0.2, 0.25))
SPACE = DesignSpace([Variable("part_x", -0.45, 0.45), Variable("part_y", 0.05, 0.55)])
STUDY = {"name": st.sampled_from(["s", "small"]), "space": st.just(SPACE), "build_scene": st.just(part_scene),
         "population": st.just([ROBOT]), "tasks": st.just([Task("pick", effector="tip", target="part")]),
         "objectives": st.sampled_from([("accessibility",), ("rula", "fatigue"), ("accessibility", "accessibility"),
                                        ("accommodation", "rula")]),
         "planner": st.just(PlannerSettings()), "policy": st.sampled_from(["default", None]),
         "evaluation": st.just(EvaluationSettings()), "constraints": st.just(()), "description": st.just("d"),
         "reach_constraint": st.sampled_from(["everyone", "none", 0.9, 1.0]), "pop_size": st.integers(2, 30),
         "n_gen": st.integers(1, 10),
         "quick": st.tuples(st.integers(2, 8), st.integers(1, 3))}
STUDY_TOKENS = ("study name", "space", "build_scene", "population", "tasks", "task names", "objective", "planner",
                "policy", "evaluation", "constraints", "reach_constraint", "description", "pop_size", "n_gen",
                "quick")


@FUZZ
@given(data=st.data())
def test_study_under_fuzzing(data):
    kw = {k: data.draw(st.one_of(v, NASTY) if data.draw(st.booleans(), label=f"nasty {k}") else v, label=k)
          for k, v in STUDY.items()}
    s = _build(Study, kw, STUDY_TOKENS)
    if s is None:
        return
    assert isinstance(s.name, str) and s.name and isinstance(s.description, str)
    assert s.objectives and len(set(s.objectives)) == len(s.objectives)
    assert all(type(n) is int for n in (s.pop_size, s.n_gen, *s.quick))
    s.make_policy()


# ---------------------------------------------------------------------- regressions found by fuzzing
_TASK = {"name": "pick", "effector": "tip", "target": "part"}


def _study(**changes):
    base = {"name": "s", "space": SPACE, "build_scene": part_scene, "population": [ROBOT],
            "tasks": [Task(**_TASK)]}
    return Study(**{**base, **changes})


@pytest.mark.parametrize(("build", "field"), [
    # before: TypeError / ValueError / OverflowError, or accepted and failing later
    (lambda: DesignSpace(None), "variables"),                                       # TypeError
    (lambda: Variable("a", unit=None), "a.unit"),                                  # accepted
    (lambda: Variable("a", kind="choice", choices=None), "a.choices"),             # TypeError
    (lambda: Variable("a", kind="choice", choices=("oak", "oak")), "a.choices"),   # accepted, encode(decode) broken
    (lambda: Variable("a", kind="choice", choices=(1, "1")), "a.choices"),         # accepted, --design 1 ambiguous
    (lambda: Variable("a", kind="choice", choices=(object(), 2)), "a.choices"),    # accepted, archive json.dumps fails
    (lambda: Variable("a", low=10**400), "a.low"),                                 # OverflowError
    (lambda: Task(**{**_TASK, "posture": np.array([1.0, 2.0])}), "posture"),       # ValueError (truth of an array)
    (lambda: Task(**{**_TASK, "active": False}), "active"),                        # TypeError
    (lambda: Task(**{**_TASK, "active": ""}), "active"),                           # accepted as no joints
    (lambda: Task(**{**_TASK, "active": (0, 0)}), "active"),                       # accepted, duplicated joint
    (lambda: Task(**{**_TASK, "gaze": False}), "gaze"),                            # accepted
    (lambda: Task(**{**_TASK, "effector": 5}), "effector"),                        # accepted
    (lambda: Task(**{**_TASK, "target": (float("nan"), 0.0, 0.0)}), "target"),     # accepted until planning
    (lambda: Task(**{**_TASK, "load_kg": 10**400}), "load_kg"),                    # OverflowError
    (lambda: PlannerSettings(step=10**400), "step"),                               # OverflowError
    (lambda: EvaluationSettings(seated_trunk_supported=None), "seated_trunk_supported"),  # accepted
    (lambda: EvaluationSettings(aggregate=np.array(["mean", "worst"])), "aggregate"),     # ValueError
    (lambda: _study(tasks=None), "tasks"),                                         # TypeError
    (lambda: _study(objectives=None), "objectives"),                               # TypeError
    (lambda: _study(objectives=[np.array([1, 2])]), "objective"),                  # ValueError
    (lambda: _study(policy=np.array([1.0, 2.0])), "policy"),                       # ValueError
    (lambda: _study(quick=None), "quick"),                                         # TypeError
    (lambda: _study(constraints=None), "constraints"),                             # TypeError
    (lambda: _study(description=None), "description"),                             # accepted
    (lambda: _study(reach_constraint=np.array(["everyone"])), "reach_constraint"),
])
def test_bad_definition_is_an_input_error_naming_the_field(build, field):
    with pytest.raises(InputError, match=re.escape(field)):
        build()


def test_good_definitions_are_unchanged():
    """What validation keeps: a point target becomes a tuple of floats, indices stay ints."""
    t = Task("pick", effector="tip", target=[0.3, 0.2, 0], active=[0, np.int64(2)])
    assert t.target == (0.3, 0.2, 0.0) and t.active == (0, 2) and all(type(a) is int for a in t.active)
    assert Variable("m", kind="choice", choices=["oak", "pine", 3]).choices == ("oak", "pine", 3)
