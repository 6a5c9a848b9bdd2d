"""Deprecated: ``kinematics.anthropometry`` is ``kinematics.model.anthropometry`` (segment
ratios) and ``kinematics.model.population`` (``Population``) since 0.2 (a shim, kept for one
release)."""

from kinematics.deprecation import moved
from kinematics.model import anthropometry as _new
from kinematics.model import population as _population

__all__ = moved(globals(), _new, _population, note="POSTURES is kinematics.model.human's")
