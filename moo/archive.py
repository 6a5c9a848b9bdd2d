"""Deprecated: ``moo.archive`` is ``moo.search.archive`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import archive as _new

__all__ = moved(globals(), _new)
