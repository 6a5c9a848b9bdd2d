"""The viewer of a results folder (``cedo view``): a viser server on 127.0.0.1 showing a front
design's scene and its population playing their planned trajectories.

:class:`Viewer` is a :class:`moo.view.stage.Stage` (the scene, the people, the playback and the
breakdown) with a panel of the front; its callbacks are plain methods
(:meth:`Viewer.choose_design`, and the stage's :meth:`~Stage.set_frame`, :meth:`~Stage.play`,
:meth:`~Stage.pause`, :meth:`~Stage.show_person`) that the GUI's handles call and that tests
call directly. The front and its objectives come from the archive alone; choosing a design
re-plans it with ``moo.study.plan_design`` from the archive's seed, so the trajectories are the
run's own. viser is an optional dependency (``pip install "cedo[view]"``), imported when a
server starts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ergo.evaluate import score_case
from kinematics.errors import fail

from ..results import StudyResult, result_from_archive
from ..study import Study, plan_design
from .stage import ALL, FPS, GAZE_COLOUR, INSTALL, TARGET_RADIUS, Stage, fmt, free_port

__all__ = ["ALL", "FPS", "GAZE_COLOUR", "INSTALL", "TARGET_RADIUS", "Viewer", "free_port"]


class Viewer(Stage):
    """A results folder's front, one design's scene and its population's trajectories.

    Parameters
    ----------
    out : the results folder
    study : the study's code (``moo.loader.study_for_folder`` loads it, trusted); it re-plans
        the chosen design
    """

    def __init__(self, out: str | Path, study: Study) -> None:
        super().__init__(study)
        self.out = Path(out)
        self.result: StudyResult = result_from_archive(study, self.out)
        self.seed = self.result.seed
        F = self.result.F[self.result.front]
        # The front in the order of its first objective, then the others: a stable listing.
        self.front = [int(self.result.front[k]) for k in np.lexsort(F.T[::-1])]
        self.design: int | None = None          # index into self.front

    # ----------------------------------------------------------------- the front
    def front_rows(self) -> list[dict]:
        """One dict per front design, in the listing's order: variables, then objectives."""
        rows = []
        for i in self.front:
            row = dict(self.result.designs[i])
            row.update({o: float(v) for o, v in zip(self.study.objectives, self.result.F[i], strict=True)})
            rows.append(row)
        return rows

    def front_labels(self) -> list[str]:
        """The dropdown's text of each front design: its number and objectives."""
        return [f"#{k + 1}: " + ", ".join(f"{o} {fmt(row[o])}" for o in self.study.objectives)
                for k, row in enumerate(self.front_rows())]

    def front_markdown(self) -> str:
        names = list(self.study.space.names) + list(self.study.objectives)
        lines = ["| # | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 1)]
        for k, row in enumerate(self.front_rows()):
            lines.append(f"| {k + 1} | " + " | ".join(fmt(row[n]) for n in names) + " |")
        return "\n".join(lines)

    # ----------------------------------------------------------------- callbacks
    def choose_design(self, k: int) -> None:
        """Show the k-th front design (0-based, listing order): re-plan it from the archive's
        seed, score each case, and redraw the scene and the people at frame 0."""
        if not (isinstance(k, int) and 0 <= k < len(self.front)):
            raise fail("design", k, f"a front design's index 0..{len(self.front) - 1}")
        with self._lock:
            x = self.result.X[self.front[k]]
            scene, cases = plan_design(self.study, x, self.seed)
            self.design = k
            self._sync("design", self.front_labels()[k])
            self.show(scene, cases, [score_case(c, scene, self.study.evaluation) for c in cases])

    # ----------------------------------------------------------------- the server
    def start(self, port: int | None = None) -> int:
        """Serve the viewer on 127.0.0.1 (``port``, or a free one); show the first front
        design. Returns the port. InputError naming the install command without viser."""
        self._open_server(port, f"cedo view: {self.study.name}")
        self._build_gui()
        self.choose_design(0)
        self._start_playback()
        return int(self.server.get_port())

    def _build_gui(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Front"):
            self._gui["design"] = gui.add_dropdown("Design", self.front_labels())
            gui.add_markdown(self.front_markdown())
        self._build_playback_gui()
        labels = self.front_labels()
        self._gui["design"].on_update(
            lambda e: None if labels.index(e.target.value) == self.design else self.choose_design(
                labels.index(e.target.value)))
