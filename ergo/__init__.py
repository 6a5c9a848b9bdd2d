"""Ergonomics: pure functions on postures and plans (posture angles, RULA, joint statics and
fatigue, visibility, accessibility), the registry of objectives and the evaluation of a design
from its plans. Knows nothing of optimisation.

Public here: the evaluation of plans (``ergo.evaluate``) and the registry of objectives
(``ergo.objectives``); the models have their modules (``ergo.rula``, ``ergo.fatigue``,
``ergo.posture``, ``ergo.statics``, ``ergo.visibility``, ``ergo.accessibility``,
``ergo.held_posture``: the posture a case is scored in)."""

from kinematics.errors import InputError

# evaluate is a function and a module: imported now, not lazily (kinematics.lazy), so that the
# module never binds over the function
from .evaluate import Case, CaseScore, Evaluation, EvaluationSettings, accommodated, aggregate, evaluate, score_case
from .objectives import OBJECTIVES, ObjectiveSpec, spec

__all__ = ["OBJECTIVES", "Case", "CaseScore", "Evaluation", "EvaluationSettings", "InputError", "ObjectiveSpec",
           "accommodated", "aggregate", "evaluate", "score_case", "spec"]
