"""Deprecated: ``moo.view.geometry`` is ``moo.geometry`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo import geometry as _new

__all__ = moved(globals(), _new)
