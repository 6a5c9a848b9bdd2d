"""The search: the pymoo problem over a study's design space (``problem``), the algorithms by name
(``algorithms``: NSGA-II, NSGA-III, SMS-EMOA, AGE-MOEA2), the run and its resume (``run``), the
SQLite archive (``archive``), the folder's lock (``lock``), what can go wrong and what the run does
about it (``faults``; ``stops``: how a run stops), the front's indicators (``indicators``), the
result and its folder (``results``) and finding a study (``loader``: the ``cedo.studies`` entry
points, a file, a module; ``registry``: the entry points and the studies' descriptions, read
without running a study). Knows nothing of the report or the viewers: its callers (``moo.cli``,
``moo.report.outputs``) write the report after it."""

from kinematics.lazy import lazy_names

__all__ = ["ARCHIVE", "Archive", "DesignFailed", "DesignFailure", "Evaluator", "FolderInUse", "FolderLock",
           "Interrupted", "LayoutProblem", "RunStopped", "StudyResult", "WorkerDeaths", "builtin_studies",
           "hypervolume", "load_study", "natural", "non_dominated", "read_snapshot", "resolve_study",
           "result_from_archive", "resume", "run_study", "save", "study_for_folder", "study_reference", "versions",
           "x_key"]

__getattr__, __dir__ = lazy_names(__name__, {
    ".archive": ("ARCHIVE", "Archive", "read_snapshot", "x_key"),
    ".faults": ("DesignFailed", "DesignFailure", "Interrupted", "RunStopped", "WorkerDeaths"),
    ".indicators": ("hypervolume", "natural", "non_dominated"),
    ".loader": ("builtin_studies", "load_study", "resolve_study", "study_for_folder", "study_reference"),
    ".lock": ("FolderInUse", "FolderLock"),
    ".problem": ("Evaluator", "LayoutProblem"),
    ".results": ("StudyResult", "result_from_archive", "save", "versions"),
    ".run": ("resume", "run_study"),
})
