"""Motion planning: the paper's greedy single-objective planner (SOO, Figs. 1 and 3), the
intervention agents that get it out of local minima, and the co-operation policy (Fig. 4c).
The planner never builds a scene or touches FCL: it asks a checker. Knows nothing of
ergonomics, pymoo or drawing.

Modules: ``contracts`` (what a plan is asked and answers, what an agent sees and proposes),
``soo`` (the planner), ``reach`` (whether a target is within reach, the postures that reach
it), one per kind of agent (``step``, ``posture``, ``sampling``, ``connect``, ``guidance``,
``operators``), ``motion`` (the agents' shared helpers), ``policy`` (which agent
acts), ``start`` (a start moved out of collision), ``blocking`` (the pair a failed plan
names) and ``reference`` (a plain planner, the oracle of the tests and benchmarks)."""

from kinematics.lazy import lazy_names

__all__ = ["Backtrack", "Checker", "ConnectEscape", "CooperationPolicy", "Gaze", "Intervention", "InterventionEvent",
           "MotionCaptureGuidance", "Objective", "Operator", "OperatorView", "PlanResult", "PlanStatus",
           "PlannerSettings", "PlannerState", "PlanningProblem", "Policy", "PosturePerturbation", "Proposal", "Reach",
           "ReplayOperator", "SOOPlanner", "SamplingEscape", "StartFit", "StepEscalation", "TerminalOperator",
           "default_policy", "free_start", "plan", "reach_radius"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.planning.connect": ("ConnectEscape",),
    "kinematics.planning.contracts": ("Checker", "Gaze", "Intervention", "InterventionEvent", "PlannerSettings",
                                      "PlannerState", "PlanningProblem", "PlanResult", "PlanStatus", "Policy",
                                      "Proposal", "Reach"),
    "kinematics.planning.guidance": ("MotionCaptureGuidance",),
    "kinematics.planning.objective": ("Objective",),
    "kinematics.planning.operators": ("Operator", "OperatorView", "ReplayOperator", "TerminalOperator"),
    "kinematics.planning.policy": ("CooperationPolicy", "default_policy"),
    "kinematics.planning.posture": ("Backtrack", "PosturePerturbation"),
    "kinematics.planning.reach": ("reach_radius",),
    "kinematics.planning.sampling": ("SamplingEscape",),
    "kinematics.planning.soo": ("SOOPlanner", "plan"),
    "kinematics.planning.start": ("StartFit", "free_start"),
    "kinematics.planning.step": ("StepEscalation",),
})
