"""Multi-objective optimisation of layouts, in rooms: the shared core at the top (``space``: the
design space; ``study``: ``Study``, ``Task`` and ``evaluate_design``, the one evaluation path;
``starts``: a case's start posture; ``attempts``, ``definition``, ``summary``, ``geometry``),
``search`` (pymoo, the run, the archive), ``report`` (report, plots, decision aids), ``view``
(the browser tools) and ``cli`` (the ``cedo`` command: the search, then the report). Arrows
point down: the core imports no room, the search neither the report nor the viewers, the report
not the viewers."""

from kinematics.lazy import lazy_names

__all__ = ["DesignResult", "DesignSpace", "InputError", "Study", "Task", "Variable", "VariableKind",
           "evaluate_design", "plan_design"]

__getattr__, __dir__ = lazy_names(__name__, {
    "kinematics.errors": ("InputError",),
    ".space": ("DesignSpace", "Variable", "VariableKind"),
    ".study": ("DesignResult", "Study", "Task", "evaluate_design", "plan_design"),
})
