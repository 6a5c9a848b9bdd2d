"""Deprecated: ``moo.decision_page`` is ``moo.report.decision_page`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import decision_page as _new

__all__ = moved(globals(), _new)
