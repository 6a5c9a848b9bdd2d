"""Deprecated: ``moo.loader`` is ``moo.search.loader`` since 0.2 (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.search import loader as _new

__all__ = moved(globals(), _new)
