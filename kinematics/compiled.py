"""Whether numba's on-disk cache already holds cedo's kernels.

Every kernel is ``@njit(cache=True)``: the first process that calls it with a new type signature
compiles it (about a minute of CPU for a design's evaluation, all kernels together) and writes
the machine code to numba's cache (``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the source);
later processes load it in milliseconds. :func:`kernels_cached` says whether that first compile
is still to come, so that a run can compile once, in one worker, before the others start, and
say so (``moo.search.run``).
"""

from __future__ import annotations

import os

from kinematics.model.fk_kernels import fk_batch
from kinematics.planning.connect_kernels import connect_run
from kinematics.planning.greedy_kernels import greedy_run
from kinematics.planning.walk_kernels import walk_tries
from kinematics.scene.collision_kernels import screen_many

# The largest kernels of a design's evaluation: if their cache indexes exist, so do the others'.
PROBES = (greedy_run, screen_many, walk_tries, connect_run, fk_batch)


def kernels_cached() -> bool:
    """True when numba's cache holds an index for each of the probe kernels (a run loads them
    instead of compiling them); False on a first run, or after an upgrade changed their source.
    An index that exists says nothing of its CPU or numba version: a stale one is recompiled as
    usual, only without the note."""
    try:
        return all(os.path.isfile(k._cache._cache_file._index_path) for k in PROBES)
    except AttributeError:      # another numba's internals (or caching off): say nothing, compile as usual
        return True
