"""Motion planning: the paper's greedy single-objective planner (SOO, Figs. 1 and 3), the
intervention agents that get it out of local minima, and the co-operation policy (Fig. 4c).
The planner never builds a scene or touches FCL: it asks a checker. Knows nothing of
ergonomics, pymoo or drawing.

Modules: ``contracts`` (what a plan is asked and answers, what an agent sees and proposes),
``soo`` (the planner), ``reach`` (whether a target is within reach, the postures that reach
it), one per kind of agent (``step``, ``posture``, ``sampling``, ``connect``, ``guidance``,
``operators``), ``motion`` (the agents' shared helpers), ``policy`` (which agent
acts) and ``reference`` (a plain planner, the oracle of the tests and benchmarks)."""

from kinematics.planning.connect import ConnectEscape
from kinematics.planning.contracts import (
    Checker,
    Gaze,
    Intervention,
    InterventionEvent,
    PlannerSettings,
    PlannerState,
    PlanningProblem,
    PlanResult,
    PlanStatus,
    Policy,
    Proposal,
    Reach,
)
from kinematics.planning.guidance import MotionCaptureGuidance
from kinematics.planning.objective import Objective
from kinematics.planning.operators import Operator, OperatorView, ReplayOperator, TerminalOperator
from kinematics.planning.policy import CooperationPolicy, default_policy
from kinematics.planning.posture import Backtrack, PosturePerturbation
from kinematics.planning.reach import reach_radius
from kinematics.planning.sampling import SamplingEscape
from kinematics.planning.soo import SOOPlanner, plan
from kinematics.planning.step import StepEscalation

__all__ = ["Backtrack", "Checker", "ConnectEscape", "CooperationPolicy", "Gaze", "Intervention", "InterventionEvent",
           "MotionCaptureGuidance", "Objective", "Operator", "OperatorView", "PlanResult", "PlanStatus",
           "PlannerSettings", "PlannerState", "PlanningProblem", "Policy", "PosturePerturbation", "Proposal", "Reach",
           "ReplayOperator", "SOOPlanner", "SamplingEscape", "StepEscalation", "TerminalOperator", "default_policy",
           "plan", "reach_radius"]
