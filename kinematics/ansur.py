"""Deprecated: ``kinematics.ansur`` is ``kinematics.model.ansur`` (the figures) and
``kinematics.model.ansur_derive`` (their derivation) since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.model import ansur as _new
from kinematics.model import ansur_derive as _derive

__all__ = moved(globals(), _new, _derive)
