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

from ergo.evaluate import Case, score_case
from kinematics.errors import InputError, fail

from ..report.decision import select_designs
from ..report.display import (
    RoundedCheck,
    bound_lines,
    bound_marks,
    design_text,
    objective_text,
    objectives_text,
    rounded_check,
    short_name,
    value_text,
)
from ..report.style import sense
from ..search.results import StudyResult, accommodation, accommodation_line, reach_rule, result_from_archive
from ..study import Study, plan_design
from ..text import markdown_text
from .operator import OperatorSession, log_path
from .stage import ALL, FPS, GAZE_COLOUR, INSTALL, TARGET_RADIUS, Stage, free_port

__all__ = ["ALL", "FPS", "GAZE_COLOUR", "INSTALL", "TARGET_RADIUS", "Viewer", "free_port"]


class Viewer(Stage):
    """A results folder's front, one design's scene and its population's trajectories.

    Parameters
    ----------
    out : the results folder
    study : the study's code (``moo.search.loader.study_for_folder`` loads it, trusted); it re-plans
        the chosen design
    check_rounded : evaluate the chosen design's rounded values again (``moo.report.display.rounded_check``)
        and show whether they reproduce its scores
    """

    def __init__(self, out: str | Path, study: Study, *, check_rounded: bool = True) -> None:
        super().__init__(study)
        self.out = Path(out)
        self.result: StudyResult = result_from_archive(study, self.out)
        self.seed = self.result.seed
        # The front by design number (the archive's id, as in the report, front.csv and the command line).
        self.front = sorted((int(i) for i in self.result.front), key=self.result.number)
        knee = select_designs(self.result).get("knee")
        self.knee = self.front.index(knee) if knee in self.front else 0     # listing position it opens on
        self.design: int | None = None          # index into self.front
        self.session: OperatorSession | None = None      # the latest re-plan with a person as operator
        self.check: RoundedCheck | None = None           # the shown design's rounded values, evaluated again
        self.check_rounded = check_rounded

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
        """The dropdown's text of each front design: its number (the archive's id), its rounded
        objectives, and "knee" on the knee point (``moo.report.decision.select_designs``)."""
        return [f"#{self.result.number(i)}: " + objectives_text(self.study.objectives, self.result.F[i])
                + (" (knee)" if k == self.knee else "") for k, i in enumerate(self.front)]

    def front_markdown(self) -> str:
        """The front as two narrow tables that fit the panel: the objectives (and the people
        accommodated) and the variables rounded to what a designer can build (\u2020 on a bound),
        by design number, their short headers explained; after the lines on how reach limits it,
        on the people accommodated and on the bounds the front hits."""
        study, result = self.study, self.result
        fitted, people = accommodation(result), len(study.members)
        md = markdown_text          # every cell is text (a design's value comes from the archive), never markup
        objectives, variables = list(study.objectives), list(study.space.variables)
        lines = [md(reach_rule(result)), "", md(accommodation_line(result)), ""]
        lines += [md(f"bound: {line}") + "\n" for line in bound_lines(result)]
        lines += ["| # | " + " | ".join(md(short_name(o)) for o in objectives) + " | accommodated |",
                  "|" + "---|" * (len(objectives) + 2)]
        for i in self.front:
            share = f"{fitted[i] * people:.0f} / {people}" if np.isfinite(fitted[i]) else "-"
            knee = " \\*" if i == self.front[self.knee] else ""
            lines.append(f"| {result.number(i)}{knee} | " + " | ".join(md(objective_text(f)) for f in result.F[i])
                         + f" | {share} |")
        lines += ["", md("; ".join(f"{short_name(o)}: {o} ({sense(o)})" for o in objectives)
                         + "; accommodated: the people all of whose tasks reached; *: the knee"), "",
                  "| # | " + " | ".join(md(short_name(v.name)) for v in variables) + " |",
                  "|" + "---|" * (len(variables) + 1)]
        for i in self.front:
            marks = bound_marks(result, i)
            lines.append(f"| {result.number(i)} | " + " | ".join(
                md(value_text(v, result.designs[i][v.name], unit=False)) + (" \u2020" if v.name in marks else "")
                for v in variables) + " |")
        lines += ["", md("; ".join(f"{short_name(v.name)}: {v.name}" + (f" [{v.unit}]" if v.unit else "")
                                   for v in variables) + "; \u2020: on a bound")]
        return "\n".join(lines)

    def design_markdown(self) -> str:
        """The shown design: its number, its rounded values and objectives, and the rounded values
        evaluated again (``moo.report.display.rounded_check``, made when the design is chosen)."""
        if self.design is None:
            return ""
        i = self.front[self.design]
        md = markdown_text
        lines = [f"**Design #{self.result.number(i)}**" + (" (knee)" if self.design == self.knee else ""), "",
                 md(design_text(self.study.space, self.result.designs[i], sep="; ")), "",
                 md(objectives_text(self.study.objectives, self.result.F[i]))]
        if self.check is not None:
            lines += ["", md(self.check.text)]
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
            self.check = rounded_check(self.study, self.result, self.front[k]) if self.check_rounded else None
            self._sync("design", self.front_labels()[k])
            if "shown" in self._gui:
                self._gui["shown"].content = self.design_markdown()
            self.show(scene, cases, [score_case(c, scene, self.study.evaluation) for c in cases])

    # ----------------------------------------------------------------- the server
    def start(self, port: int | None = None) -> int:
        """Serve the viewer on 127.0.0.1 (``port``, or a free one); show the knee design.
        Returns the port. InputError naming the install command without viser."""
        self._open_server(port, f"cedo view: {self.study.name}")
        self._build_gui()
        self._build_operator_gui()
        self.choose_design(self.knee)
        self._start_playback()
        return int(self.server.get_port())

    def stop(self) -> None:
        """Stop an operator session (its open minimum is answered abort), playback and the server."""
        if self.session is not None:
            self.session.stop()
        super().stop()

    def _build_gui(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Front"):
            self._gui["design"] = gui.add_dropdown("Design", self.front_labels(),
                                                   initial_value=self.front_labels()[self.knee])
            self._gui["shown"] = gui.add_markdown(self.design_markdown())
            gui.add_markdown(self.front_markdown())
        self._build_playback_gui()
        labels = self.front_labels()
        self._gui["design"].on_update(
            lambda e: None if labels.index(e.target.value) == self.design else self.choose_design(
                labels.index(e.target.value)))

    # ----------------------------------------------------------------- the operator (paper Fig. 12)
    def case_labels(self) -> list[str]:
        """"person / task" of each case, in the order of ``cases`` (members, then tasks)."""
        return [f"{m.label} / {t.name}" for m in self.study.members for t in self.study.tasks]

    def operate(self, ci: int) -> OperatorSession:
        """Re-plan case ci of the chosen design with the person in the browser as operator,
        from the archive's seed, in a background thread; the decisions go to
        ``OUT/operator/design<k>-<person>-<task>.json``. When the plan ends, the case and its
        breakdown row are the new plan's and the timeline plays it."""
        if self.session is not None and self.session.running:
            raise fail("operator", "a session is running", "finish it (or end its plan) first")
        if not (isinstance(ci, int) and 0 <= ci < len(self.cases)):
            raise fail("case", ci, f"a case index 0..{len(self.cases) - 1}")
        with self._lock:
            if self.session is not None:
                self.session.panel.detach()
            design, case = self.design, self.cases[ci]
            for h in self._people[ci] if ci < len(self._people) else ():
                h.visible = False                  # the panel draws this person now
            session = OperatorSession(self.study, self.result.X[self.front[design]], self.seed, case,
                                      log_path(self.out, self.result.number(self.front[design]), case.label,
                                               case.task),
                                      on_done=lambda new: self._operated(design, ci, new))
            self.session = session.start(self.server)         # shown once it runs
        return session

    def _operated(self, design: int, ci: int, case: Case) -> None:
        with self._lock:
            if design != self.design:
                return                             # another design is shown now
            self.cases[ci] = case
            self.scores[ci] = score_case(case, self.scene, self.study.evaluation)
            self.frame = 0
            if self.server is not None:
                self._draw_design()

    def _build_operator_gui(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Operator at the local minima"):
            self._gui["case"] = gui.add_dropdown("Case", self.case_labels())
            self._gui["operate"] = gui.add_button("Re-plan with me as operator")
        self._gui["operate"].on_click(lambda _: self._operate_from_gui())

    def _operate_from_gui(self) -> None:
        try:
            self.operate(self.case_labels().index(self._gui["case"].value))
        except InputError as exc:                  # a session runs: say so in the panel
            if self.session is not None:
                self.session.panel.say(f"refused: {exc}")
