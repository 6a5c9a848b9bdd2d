"""Deprecated: ``moo.problem`` is ``moo.search.problem`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import problem as _new

__all__ = moved(globals(), _new)
