"""Deprecated: ``kinematics.mdh`` is ``kinematics.model.mdh`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import mdh as _new

__all__ = moved(globals(), _new)
