"""Deprecated: ``kinematics.body`` is ``kinematics.model.body`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import body as _new

__all__ = moved(globals(), _new)
