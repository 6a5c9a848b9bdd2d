"""Deprecated: ``kinematics.interventions`` is the agents' modules of ``kinematics.planning``
(``step``, ``posture``, ``guidance``, ``sampling``, ``operators``, ``policy``, ``motion``)
since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from kinematics.planning import guidance as _guidance
from kinematics.planning import motion as _motion
from kinematics.planning import operators as _operators
from kinematics.planning import policy as _policy
from kinematics.planning import posture as _posture
from kinematics.planning import sampling as _sampling
from kinematics.planning import step as _step

__all__ = moved(globals(), _step, _posture, _guidance, _sampling, _operators, _policy, _motion)
