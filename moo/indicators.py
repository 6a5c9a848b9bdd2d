"""Deprecated: ``moo.indicators`` is ``moo.search.indicators`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import indicators as _new

__all__ = moved(globals(), _new)
