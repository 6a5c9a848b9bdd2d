"""Deprecated: ``moo.embed`` is ``moo.report.embed`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import embed as _new

__all__ = moved(globals(), _new)
