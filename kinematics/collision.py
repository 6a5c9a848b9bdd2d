"""Deprecated: ``kinematics.collision`` is ``kinematics.scene.collision`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.scene import collision as _new

__all__ = moved(globals(), _new)
