"""Deprecated: ``kinematics.show`` is ``kinematics.draw`` since 0.2 (a shim, kept for one release)."""

from kinematics import draw as _new
from kinematics.deprecation import moved

__all__ = moved(globals(), _new)
