"""Deprecated: ``kinematics.fk_kernels`` is ``kinematics.model.fk_kernels`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import fk_kernels as _new

__all__ = moved(globals(), _new)
