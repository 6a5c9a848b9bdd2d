"""Deprecated: ``kinematics.human`` is ``kinematics.model.human`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import human as _new

__all__ = moved(globals(), _new)
