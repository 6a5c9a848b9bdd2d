"""Deprecated: ``moo.decision`` is ``moo.report.decision`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import decision as _new

__all__ = moved(globals(), _new)
