"""Deprecated: ``moo.page`` is ``moo.report.page`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import page as _new

__all__ = moved(globals(), _new)
