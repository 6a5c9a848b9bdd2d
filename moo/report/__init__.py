"""The report of a run: the page (``report``: ``report.html``), the pictures (``plots``,
``drivers``), the decision aids (``decision``: the knee rule and the design selection, the
objectives' conflicts, the spans that work for everyone; ``decision_page``), the page's pieces
(``page``, ``style``, ``embed``, ``incidents``), the 3-D replay (``replay3d`` and its
``replay3d.js``) and ``outputs`` (the report after the search, for the command line and Python
users). Reads what the search wrote (``moo.search``); knows nothing of the viewers.

The names of 0.1's module ``moo.report`` (now ``moo.report.report``) are importable from here
as before."""

from kinematics.lazy import lazy_names

__all__ = ["ACTION_LEVEL_TEXT", "BUDGET_FIELDS", "ERROR_PROBE", "HV_REFERENCE", "REPORT", "STATUS_TEXT", "STYLE",
           "breakdown_html", "budget_warning", "ideal_distance", "interactive_front", "labels_by_design", "make_plots",
           "render_html", "report_from_folder", "resume_and_report", "run_and_report", "select_designs",
           "write_plots_and_report", "write_report"]

__getattr__, __dir__ = lazy_names(__name__, {
    ".decision": ("ideal_distance", "labels_by_design", "select_designs"),
    ".outputs": ("resume_and_report", "run_and_report", "write_plots_and_report"),
    ".plots": ("make_plots",),
    ".report": ("ACTION_LEVEL_TEXT", "BUDGET_FIELDS", "ERROR_PROBE", "HV_REFERENCE", "REPORT", "STATUS_TEXT", "STYLE",
                "breakdown_html", "budget_warning", "interactive_front", "render_html", "report_from_folder",
                "write_report"),
})
