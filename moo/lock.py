"""Deprecated: ``moo.lock`` is ``moo.search.lock`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import lock as _new

__all__ = moved(globals(), _new)
