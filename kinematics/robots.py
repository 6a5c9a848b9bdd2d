"""Deprecated: ``kinematics.robots`` is ``kinematics.model.robots`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import robots as _new

__all__ = moved(globals(), _new)
