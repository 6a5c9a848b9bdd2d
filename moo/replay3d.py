"""Deprecated: ``moo.replay3d`` is ``moo.report.replay3d`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import replay3d as _new

__all__ = moved(globals(), _new)
