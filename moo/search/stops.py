"""How a run stops before its end: :class:`RunStopped` (not bad input; the command line prints
one line and exits with 2) and :class:`Interrupted` (a signal; exit 128 + its number).

Apart from ``moo.search.faults``, which raises them, so that the command line can catch them
without loading the search (``cedo --help`` stays quick)."""

from __future__ import annotations

import signal


class RunStopped(Exception):
    """A run stopped before its end for a reason that is not bad input; its message says how to
    continue. ``traceback``: the first failure's, when a design's failure stopped it."""

    def __init__(self, message: str, traceback: str | None = None) -> None:
        super().__init__(message)
        self.traceback = traceback


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT, SIGTERM); ``str()`` is the message for the user
    and ``exit_status`` 128 + the signal number (130, 143)."""

    def __init__(self, signum: int = signal.SIGINT, message: str = "") -> None:
        super().__init__(message or "interrupted")
        self.signum = int(signum)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name


def raise_interrupted(signum: int, frame: object) -> None:
    """A signal handler that turns SIGTERM (or any signal) into :class:`Interrupted`."""
    raise Interrupted(signum)
