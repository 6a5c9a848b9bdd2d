"""Deprecated: ``moo.plots`` is ``moo.report.plots`` since 0.2, and the design selection (the
knee rule) is ``moo.report.decision``'s (a shim, kept for one release)."""

from kinematics.deprecation import moved
from moo.report import plots as _new
from moo.report.decision import ideal_distance, labels_by_design, select_designs

__all__ = [*moved(globals(), _new, note="select_designs, ideal_distance and labels_by_design are "
                                        "moo.report.decision's"),
           "ideal_distance", "labels_by_design", "select_designs"]
