"""Deprecated: ``moo.outputs`` is ``moo.report.outputs`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import outputs as _new

__all__ = moved(globals(), _new)
