"""The search: the pymoo problem over a study's design space (``problem``), the algorithms by name
(``algorithms``: NSGA-II, NSGA-III, SMS-EMOA, AGE-MOEA2), the run and its resume (``run``), the
SQLite archive (``archive``), the folder's lock (``lock``), what can go wrong and what the run does
about it (``faults``), the front's indicators (``indicators``), the result and its folder
(``results``) and finding a study (``loader``: the ``cedo.studies`` entry points, a file, a module).
Knows nothing of the report or the viewers: its callers (``moo.cli``, ``moo.report.outputs``) write
the report after it."""

from .archive import ARCHIVE, Archive, read_snapshot, x_key
from .faults import DesignFailed, DesignFailure, Interrupted, RunStopped, WorkerDeaths
from .indicators import hypervolume, natural, non_dominated
from .loader import builtin_studies, load_study, resolve_study, study_for_folder, study_reference
from .lock import FolderInUse, FolderLock
from .problem import Evaluator, LayoutProblem
from .results import StudyResult, result_from_archive, save, versions
from .run import resume, run_study

__all__ = ["ARCHIVE", "Archive", "DesignFailed", "DesignFailure", "Evaluator", "FolderInUse", "FolderLock",
           "Interrupted", "LayoutProblem", "RunStopped", "StudyResult", "WorkerDeaths", "builtin_studies",
           "hypervolume", "load_study", "natural", "non_dominated", "read_snapshot", "resolve_study",
           "result_from_archive", "resume", "run_study", "save", "study_for_folder", "study_reference", "versions",
           "x_key"]
