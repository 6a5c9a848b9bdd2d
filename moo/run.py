"""Deprecated: ``moo.run`` is ``moo.search.run`` since 0.2 (a shim, kept for one release).

The search no longer writes the report. So that a script written for 0.1 gets what it got,
this path's ``run_study`` and ``resume`` are ``moo.report.outputs.run_and_report`` and
``resume_and_report``: the search, then the plots and ``report.html`` (``run_study`` by
default, ``resume`` with ``report=True``), as before.
"""

from kinematics.deprecation import moved
from moo.search import run as _new

__all__ = moved(globals(), _new, note="run_study and resume there write no report: "
                                      "moo.report.outputs.run_and_report and resume_and_report do")
