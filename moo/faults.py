"""Deprecated: ``moo.faults`` is ``moo.search.faults`` since 0.2, its report section
``moo.report.incidents`` (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import incidents as _html
from moo.search import faults as _new

__all__ = moved(globals(), _new, _html)
