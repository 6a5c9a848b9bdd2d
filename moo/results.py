"""Deprecated: ``moo.results`` is ``moo.search.results`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import results as _new

__all__ = moved(globals(), _new)
