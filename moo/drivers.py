"""Deprecated: ``moo.drivers`` is ``moo.report.drivers`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import drivers as _new

__all__ = moved(globals(), _new)
