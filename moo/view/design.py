"""The live design session (``cedo design STUDY``): a control per design variable in the
browser; moving one re-plans the whole population on the workers and shows the scene, the
people's trajectories, the objectives and the breakdown per (person, task); a button stores
the design into a results folder's archive like any evaluated design.

:class:`DesignSession` is a :class:`moo.view.stage.Stage` (the drawing, the playback and the
breakdown of ``cedo view``) with a design panel. Its callbacks are plain methods
(:meth:`DesignSession.set_value`, :meth:`DesignSession.wait`, :meth:`DesignSession.store`)
that the GUI's handles call and that tests call directly.

How a design is evaluated: by ``moo.study.evaluate_design``, the one evaluation path of a
run, with the session's seed. Its (person, task) cases (``moo.study.evaluate_case``) run in
parallel on joblib's reusable loky pool, the one ``cedo run`` evaluates on, made at the first
request (``evaluate_design(..., map_cases=...)``), as ``moo.study.CaseJob``s: a worker keeps the
study and the design's scene across the cases it plans, and the cases that planned longest in
the last design shown are sent first; each case has its own random generator
(``moo.study.case_rng``), so it does not depend on which worker plans it, and the objectives
and constraints are the ones a run archives for that design and seed (the tests compare them).

Requests: every change of a control is a request, numbered. One evaluation runs at a time;
a newer request supersedes an older one still running (its queued cases are cancelled, its
result is dropped when it comes) or still waiting, so the page always ends on the newest.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
import struct
import tempfile
import threading
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from joblib.executor import get_memmapping_executor

from ergo.evaluate import accommodated
from kinematics.compiled import compile_planned, kernels_cached
from kinematics.errors import InputError, check_int, fail
from kinematics.scene import Scene

from ..definition import check_same_definition, fingerprint
from ..report.decision import select_designs
from ..search.archive import ARCHIVE, Archive, read_snapshot, x_key
from ..search.faults import add_to_study_json, describe_design
from ..search.loader import study_reference
from ..search.lock import FolderLock
from ..search.problem import DEFAULT_N_JOBS
from ..search.results import result_from_archive, save, versions
from ..space import Variable, VariableKind
from ..study import DesignResult, Study, build_scene, evaluate_design
from ..summary import study_record
from ..text import markdown_text
from .stage import Stage, fmt

# The archive's "generation" of a design a session stored: 0, a generation no NSGA-II run has
# (a run's first is 1), so a stored design is told from the run's own; the archive's meta
# "designed" lists their keys in the order they were stored.
DESIGNED_GENERATION = 0
DESIGNED = "designed"
POLL = 0.02                    # [s] how often a running evaluation looks for a newer request
SETTLE_S = 0.1                 # [s] a request this soon after the one before waits until the control is still
IDLE_S = 3600                  # [s] idle time after which the session's workers leave (back at the next move)
SLIDER_STEPS = 100             # a real variable's slider: at least this many steps over its range

PENDING, RUNNING, SHOWN, FAILED, SUPERSEDED = "pending", "running", "shown", "failed", "superseded"


def settle_delay(previous_at: float | None, at: float, now: float, settle: float = SETTLE_S) -> float:
    """How long a request made at ``at`` waits before it is evaluated [s]: one that came within
    ``settle`` of the one before it (``previous_at``; None: none before) is part of a drag and
    waits until the control has been still for ``settle``, so the positions a drag passes are
    not planned; a move after a pause goes at once (0)."""
    if previous_at is None or at - previous_at >= settle:
        return 0.0
    return max(0.0, at + settle - now)


class _Superseded(Exception):
    """A newer request came while the cases of this one ran on the workers."""


class _NewestRequest:
    """The newest request's number in a small file that the workers read: cancelling a case's
    future does not reach the cases loky has already queued for its workers (five of twelve),
    so a worker skips a case of an older request instead of planning it."""

    def __init__(self) -> None:
        self._fd, self.path = tempfile.mkstemp(prefix="cedo-design-", suffix=".request")
        self._close = weakref.finalize(self, _remove, self._fd, self.path)   # also a session never stopped

    def write(self, number: int) -> None:
        if self._close.alive:                    # under the session's lock: one writer
            os.lseek(self._fd, 0, os.SEEK_SET)
            os.write(self._fd, struct.pack("<q", number))

    def close(self) -> None:
        self._close()


def _remove(fd: int, path: str) -> None:
    os.close(fd)
    Path(path).unlink(missing_ok=True)


def newest_request(path: str) -> int | None:
    """The number :class:`_NewestRequest` wrote at ``path``; None once the session has ended."""
    try:
        with open(path, "rb") as fh:
            return struct.unpack("<q", fh.read(8))[0]
    except (OSError, struct.error):
        return None


@dataclass(frozen=True)
class _UnlessSuperseded:
    """A case job of request ``request`` that a worker runs only while no newer request was made
    (else it returns None: the session drops that request's result anyway)."""

    job: Any
    request: int
    path: str

    def __call__(self, mi: int, ti: int) -> Any:
        newest = newest_request(self.path)
        if newest is None or newest > self.request:
            return None
        return self.job(mi, ti)


# --------------------------------------------------------------------------- what a request gave
@dataclass(frozen=True)
class Evaluated:
    """The evaluation of one request.

    request : its number; values : the design by variable name; x : (n_var,) canonical
    result : the DesignResult (None if the study's code failed: ``error`` says how)
    scene, cases, scores : what is drawn (the scene None if it could not be built)
    seconds : wall time from the request's start to its result
    """

    request: int
    values: dict
    x: np.ndarray
    result: DesignResult | None
    scene: Scene | None
    cases: list
    scores: list
    error: str | None
    seconds: float


@dataclass(frozen=True)
class Stored:
    """What :meth:`DesignSession.store` did: the archive, whether the design was new there
    (False: it was already archived, by a run or an earlier store), and its evaluations now."""

    archive: Path
    new: bool
    n_evaluations: int


class DesignSession(Stage):
    """A live design session of a study.

    Parameters
    ----------
    study : Study
    out : the results folder :meth:`store` writes to (made if new); if it already holds
        evaluations of this study, the session starts from the knee design of its front, with
        its seed. None: nothing can be stored.
    seed : the study seed (default: the folder's, else 1); a folder's evaluations were made
        with its seed, so another one is an error
    workers : worker processes (default 2)
    study_ref : how to load the study again (recorded in a new archive, for ``cedo resume``)
    """

    def __init__(self, study: Study, out: str | Path | None = None, *, seed: int | None = None,
                 workers: int | None = None, study_ref: str | None = None) -> None:
        if not isinstance(study, Study):
            raise fail("study", study, "expected a moo.study.Study")
        super().__init__(study)
        self.out = None if out is None else Path(out)
        self.workers = DEFAULT_N_JOBS if workers is None else check_int("workers", workers, low=1)
        self.study_ref = study_ref or study_reference(study)
        folder_seed, start = self._read_folder()
        if seed is not None:
            seed = check_int("seed", seed, low=0)
            if folder_seed is not None and seed != folder_seed:
                raise fail("seed", seed, f"the results folder {str(self.out)!r} holds evaluations made with seed "
                                         f"{folder_seed}: give --seed {folder_seed}, or another --out")
        self.seed = seed if seed is not None else (folder_seed if folder_seed is not None else 1)
        space = study.space
        self.origin = "the middle of the space" if start is None else f"the knee design of {self.out}'s front"
        self.values: dict = space.decode(space.centre() if start is None else start)
        self.latest: Evaluated | None = None       # the newest evaluation shown
        self.status: dict[int, str] = {}           # request number -> PENDING .. SUPERSEDED
        self.message = ""
        self._requested = 0
        self._case_seconds: dict = {}              # (member, task) -> its plan's seconds in the last design
        self._compile_first = not kernels_cached()  # numba's cache empty: the first case compiles, alone
        self._pending: tuple[int, dict] | None = None
        self._cond = threading.Condition()
        self._closing = False
        self._newest = _NewestRequest()
        self._times: dict[int, float] = {}          # the last two requests' numbers -> when [s, monotonic]
        self._worker = threading.Thread(target=self._evaluations, name="cedo-design-evaluations", daemon=True)
        self._worker.start()
        self._request()

    # ----------------------------------------------------------------- the folder
    def _read_folder(self) -> tuple[int | None, np.ndarray | None]:
        """(the folder's seed, the knee of its front) when it holds evaluations of this study,
        else (None, None); an InputError for a folder of another study (``moo.definition``)."""
        out = self.out
        if out is None or not (out / ARCHIVE).exists():
            if out is not None and out.exists() and not out.is_dir():
                raise fail("out", str(out), "expected a folder (it exists and is a file)")
            return None, None
        snapshot = read_snapshot(out / ARCHIVE)
        meta = snapshot.meta
        if "definition" not in meta and "seed" not in meta and not snapshot.evaluations:
            return None, None                      # an archive a run made and never used
        check_same_definition(meta.get("definition"), self.study, "cedo design", out)
        seed = None if meta.get("seed") is None else int(meta["seed"])
        result = result_from_archive(self.study, out) if snapshot.evaluations else None
        if result is None or not len(result.front):
            return seed, None
        return seed, result.X[select_designs(result)["knee"]]

    # ----------------------------------------------------------------- callbacks
    def set_value(self, name: str, value: Any) -> int:
        """Set one design variable (a choice by its value or its text) and re-plan the design;
        returns the request's number (:meth:`wait` waits for it). InputError for an unknown
        variable or a value outside its bounds or choices."""
        return self.set_values({name: value})

    def set_values(self, values: Mapping[str, Any]) -> int:
        """Set several design variables at once (one request); see :meth:`set_value`."""
        if not isinstance(values, Mapping):
            raise fail("design", values, "expected a mapping of variable name to value")
        variables = {v.name: v for v in self.study.space.variables}
        new = dict(self.values)
        for name, value in values.items():
            if name not in variables:
                raise fail("design variable", name, "allowed: " + ", ".join(self.study.space.names))
            new[name] = _designer_value(variables[name], value)
        with self._cond:
            self.values = new
        for name in values:
            self._sync_control(name)
        return self._request()

    def wait(self, timeout: float = 120.0) -> Evaluated:
        """The evaluation of the newest request, once it is shown (or failed)."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                newest = self._requested
                if self.status.get(newest) in (SHOWN, FAILED):
                    return self.latest
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"request {newest} not evaluated within {timeout:g} s")
                self._cond.wait(left)

    @property
    def objectives(self) -> dict:
        """The shown design's objectives by name (natural sense); {} before the first."""
        latest = self.latest
        if latest is None or latest.result is None:
            return {}
        return latest.result.evaluation.objectives(self.study.objectives)

    def store(self) -> Stored:
        """Store the current design and its evaluation into the results folder's archive, as
        a run stores an evaluated design (the folder and the archive are made if new), and
        rewrite its front.csv and study.json. Waits for the newest request first.

        Refused (InputError): without a folder; a folder a run is writing into
        (``moo.search.lock.FolderInUse``); a folder of another study definition or seed; a design
        whose evaluation failed."""
        if self.out is None:
            raise InputError("store needs a results folder: start the session with --out RESULTS")
        shown = self.wait()
        if shown.result is None:
            raise fail("design", describe_design(shown.values), f"its evaluation failed ({shown.error}): nothing "
                                                                "to store")
        with FolderLock(self.out, command="cedo design"):
            archive = Archive(self.out / ARCHIVE)
            try:
                new = self._put(archive, shown.result)
            finally:
                archive.close()
            result = result_from_archive(self.study, self.out)
            save(result if result.versions else dataclasses.replace(result, versions=versions()))
            add_to_study_json(self.out)
        self.message = (f"stored in {self.out / ARCHIVE} ({len(result.X)} evaluations)" if new
                              else f"already in {self.out / ARCHIVE} ({len(result.X)} evaluations)")
        self._show_panel()
        return Stored(self.out / ARCHIVE, new, len(result.X))

    def _put(self, archive: Archive, result: DesignResult) -> bool:
        """Archive one evaluated design under the folder's lock: the run's meta first in a new
        archive, else the check that the archive is this study's with this seed."""
        meta = archive.meta()
        if "definition" in meta or "seed" in meta or archive.count():
            check_same_definition(meta.get("definition"), self.study, "storing a design", self.out)
            if meta.get("seed") != self.seed:
                raise fail("seed", self.seed, f"the results folder {str(self.out)!r} holds evaluations made with "
                                              f"seed {meta.get('seed')}: nothing stored")
        else:       # as run_study records a run, so that report and resume read the folder
            config = {"pop_size": self.study.pop_size, "n_gen": self.study.n_gen, "n_jobs": self.workers,
                      "backend": "loky", "study_ref": self.study_ref, "objectives": list(self.study.objectives)}
            archive.set_meta(study=self.study.name, seed=self.seed, config=config, versions=versions(),
                             study_record=study_record(self.study, self.study_ref),
                             definition=fingerprint(self.study))
        key = x_key(result.x)
        if archive.lookup([key]):
            return False
        archive.put(DESIGNED_GENERATION, result)
        archive.set_meta(**{DESIGNED: [*meta.get(DESIGNED, []), key]})
        return True

    # ----------------------------------------------------------------- requests
    def _request(self) -> int:
        with self._cond:
            self._requested += 1
            self._times[self._requested] = time.monotonic()
            self._times.pop(self._requested - 2, None)
            self._newest.write(self._requested)
            if self._pending is not None:
                self.status[self._pending[0]] = SUPERSEDED
            self._pending = (self._requested, dict(self.values))
            self.status[self._requested] = PENDING
            self._cond.notify_all()
            number = self._requested
        self._show_panel()
        return number

    def _superseded(self, request: int) -> bool:
        return self._requested > request or self._closing

    def _evaluations(self) -> None:
        """The evaluation thread: the newest request, one at a time."""
        while True:
            with self._cond:
                while True:
                    while self._pending is None and not self._closing:
                        self._cond.wait()
                    if self._closing:
                        return
                    request, values = self._pending
                    wait = settle_delay(self._times.get(request - 1), self._times[request], time.monotonic())
                    if wait <= 0:
                        break
                    self._cond.wait(wait)        # a drag: until a newer position, or the control is still
                self._pending = None
                self.status[request] = RUNNING
            evaluated = self._evaluate(request, values)
            with self._cond:
                if evaluated is None or self._superseded(request):
                    self.status[request] = SUPERSEDED        # its result, if any, is dropped
                    self._cond.notify_all()
                    continue
            self._display(evaluated)
            with self._cond:
                self.latest = evaluated
                self.status[request] = FAILED if evaluated.result is None else SHOWN
                self._cond.notify_all()
            self._show_panel()

    def pool(self) -> Any:
        """The session's workers: the reusable loky process pool that joblib's loky backend
        (``cedo run``'s) evaluates on, made at the first request and the same one after. It is
        the process's one pool: a joblib run in this process with other settings replaces it
        and the next request makes it again; a worker that died is replaced too. Idle workers
        leave after ``IDLE_S``; the process's exit ends them."""
        return get_memmapping_executor(self.workers, timeout=IDLE_S)

    def _evaluate(self, request: int, values: dict) -> Evaluated | None:
        """Evaluate the design through ``moo.study.evaluate_design``, its cases on the workers;
        None once superseded."""
        start = time.perf_counter()
        study = self.study
        x = study.space.canonical(study.space.encode(values))
        scene, planned, result, error = None, [], None, None

        def on_workers(job: Any, indices: list) -> list:
            pool = self.pool()
            # the cases that planned longest in the last design first: nearby designs cost alike,
            # and the long cases then no longer wait at the end of the queue (results in order)
            order = sorted(range(len(indices)), key=lambda k: -self._case_seconds.get(indices[k], 0.0))
            futures: list = [None] * len(indices)

            def run(ks: list) -> None:
                nonlocal scene
                for k in ks:
                    futures[k] = pool.submit(_UnlessSuperseded(job, request, self._newest.path), *indices[k])
                if scene is None:
                    scene = build_scene(study, study.space.decode(x))       # to draw, while the workers plan
                waiting = {futures[k] for k in ks}
                while waiting:
                    if self._superseded(request):
                        for f in futures:
                            if f is not None:
                                f.cancel()
                        raise _Superseded
                    _, waiting = concurrent.futures.wait(waiting, timeout=POLL)

            first = order[:1] if self._compile_first else []
            if first:            # numba's cache is empty: one worker compiles, the others then load its cache
                if self.workers > 1:        # a second one compiles from the other end meanwhile
                    pool.submit(compile_planned)
                run(first)
                self._compile_first = False
            run(order[len(first):])
            results = [f.result() for f in futures]
            if self._superseded(request) or any(r is None for r in results):     # a worker skipped a case
                raise _Superseded
            planned.extend(results)
            self._case_seconds = {index: case.result.seconds for index, (case, _) in zip(indices, planned, strict=True)}
            return planned

        try:
            result = evaluate_design(study, x, self.seed, map_cases=on_workers)
        except _Superseded:
            return None
        except concurrent.futures.BrokenExecutor as exc:      # a worker died: loky makes a fresh pool next time
            error = f"a worker died ({type(exc).__name__}); move a control to evaluate again"
        except Exception as exc:   # the study's code failed for this design: shown, not a crash
            error = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        cases, scores = [c for c, _ in planned], [s for _, s in planned]
        return Evaluated(request, values, x, result, scene, cases, scores, error, time.perf_counter() - start)

    def _display(self, evaluated: Evaluated) -> None:
        if evaluated.scene is not None and evaluated.result is not None:
            # the browsers' cameras frame the first design; later moves keep the designer's view
            self.show(evaluated.scene, evaluated.cases, evaluated.scores, reframe=self.scene is None)

    # ----------------------------------------------------------------- the server
    def start(self, port: int | None = None) -> int:
        """Serve the session on 127.0.0.1 (``port``, or a free one); the newest evaluation is
        drawn when it is ready. Returns the port. InputError naming the install command
        without viser."""
        with self._lock:
            self._open_server(port, f"cedo design: {self.study.name}")
            self._build_gui()
            if self.latest is not None:
                self._display(self.latest)
        self._show_panel()
        self._start_playback()
        return int(self.server.get_port())

    def stop(self) -> None:
        """Stop the evaluations, the workers, the playback and the server."""
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._worker.join(timeout=30)
        self._newest.close()
        super().stop()

    def __enter__(self) -> DesignSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def panel_markdown(self) -> str:
        """The design panel's text: the newest request's state, the shown design's objectives,
        constraints and people accommodated, the last store."""
        with self._cond:
            newest, latest = self._requested, self.latest
            state = self.status.get(newest)
        lines = []
        if state in (PENDING, RUNNING):
            lines.append(f"*evaluating request {newest} on {self.workers} workers...*")
        if latest is not None and latest.result is None:
            lines.append(f"**request {latest.request} failed:** {markdown_text(latest.error)}")
        elif latest is not None:
            r = latest.result
            lines.append(f"request {latest.request}, seed {self.seed}: {latest.seconds:.2f} s")
            lines += ["", "| objective | value |", "|---|---|"]
            lines += [f"| {markdown_text(o)} | {fmt(v)} |" for o, v in self.objectives.items()]
            lines += [f"| constraint {markdown_text(name)} (&lt;= 0) | {fmt(float(g))} |"
                      for name, g in zip(self.study.constraint_names, r.G, strict=True)]
            fitted, people = accommodated(r.evaluation.cases)
            lines.append(f"| people accommodated (every task reached) | {fitted} / {people} |")
        if self.message:
            lines += ["", markdown_text(self.message)]
        return "\n".join(lines)

    def _build_gui(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Design"):
            for v in self.study.space.variables:
                self._gui[_control(v.name)] = _add_control(gui, v, self.values[v.name])
                self._gui[_control(v.name)].on_update(lambda e, name=v.name: self._from_gui(name, e.target.value))
            self._gui["panel"] = gui.add_markdown("")
            self._gui["store"] = gui.add_button("Store in archive", disabled=self.out is None)
            self._gui["store"].on_click(lambda _: self._store_from_gui())
        self._build_playback_gui()

    def _from_gui(self, name: str, value: Any) -> None:
        """A control moved in a browser: a request, unless it shows the value already."""
        var = next(v for v in self.study.space.variables if v.name == name)
        if var.kind is not VariableKind.CHOICE:
            value = min(max(float(value), var.low), var.high)       # a slider's float rounding
        try:
            if _designer_value(var, value) != self.values[name]:
                self.set_value(name, value)
        except InputError as exc:
            self.message = f"error: {' '.join(str(exc).split())}"
            self._show_panel()

    def _store_from_gui(self) -> None:
        try:
            self.store()
        except (InputError, TimeoutError) as exc:    # refused (a run holds the folder, ...): said in the panel
            self.message = f"not stored: {' '.join(str(exc).split())}"
            self._show_panel()

    def _sync_control(self, name: str) -> None:
        var = next(v for v in self.study.space.variables if v.name == name)
        value = self.values[name]
        self._sync(_control(name), str(value) if var.kind is VariableKind.CHOICE else value)

    def _show_panel(self) -> None:
        panel = self._gui.get("panel")
        if panel is not None:
            panel.content = self.panel_markdown()


def _control(name: str) -> str:
    return f"variable:{name}"


def _designer_value(var: Variable, value: Any) -> Any:
    """A variable's value as the designer's (a choice also by its text), checked."""
    if var.kind is VariableKind.CHOICE and value not in var.choices:
        value = {str(c): c for c in var.choices}.get(value, value) if isinstance(value, str) else value
    return var.decode(var.encode(value))


def _slider_step(var: Variable) -> float:
    """A round step giving at least SLIDER_STEPS steps over a real variable's range."""
    return 10.0 ** math.floor(math.log10((var.high - var.low) / SLIDER_STEPS))


def _add_control(gui: Any, var: Variable, value: Any) -> Any:
    """A variable's control: a slider within its bounds (integer steps for an integer one), a
    dropdown of its choices for a choice."""
    label = f"{var.name} [{var.unit}]" if var.unit else var.name
    if var.kind is VariableKind.CHOICE:
        return gui.add_dropdown(label, [str(c) for c in var.choices], initial_value=str(value))
    if var.kind is VariableKind.INTEGER:
        return gui.add_slider(label, math.ceil(var.low), math.floor(var.high), 1, int(value))
    return gui.add_slider(label, var.low, var.high, _slider_step(var), float(value))
