"""Deprecated: ``kinematics.ik`` is ``kinematics.model.ik`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import ik as _new

__all__ = moved(globals(), _new)
