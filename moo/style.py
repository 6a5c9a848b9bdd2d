"""Deprecated: ``moo.style`` is ``moo.report.style`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import style as _new

__all__ = moved(globals(), _new)
