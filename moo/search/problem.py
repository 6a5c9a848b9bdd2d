"""The thin pymoo adapter, and the parallel evaluation of a generation with joblib.

``LayoutProblem`` carries only picklable configuration; the work is ``evaluate_design`` in
``moo.study``. ``Evaluator`` evaluates a batch of designs: designs already in the archive are
read back, the others run in parallel through joblib (2 workers by default, ``loky``; an
enclosing ``joblib.parallel_config`` is respected when n_jobs and backend are left None;
``dask`` for a Dask cluster) and each is archived as soon as it completes.

Faults (:mod:`moo.search.faults`): a design whose evaluation raises in the study's code is archived as
a failure and penalised (infeasible, worst objectives); a study without constraints (none of
its own and ``reach_constraint="none"``) then gets one internal constraint "evaluation
succeeded" (0 when it did, so runs without failures are unchanged). A loky worker that dies
costs only the designs not yet archived: they are evaluated again on a fresh pool, up to
``max_worker_restarts`` times in a run.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

import numpy as np
from pymoo.core.problem import Problem

from kinematics.compiled import compile_planned
from kinematics.errors import fail, is_int

from ..study import Study, evaluate_design
from .archive import Archive, x_key
from .faults import DesignFailed, DesignFailure, WorkerDeaths, design_failure, penalty, worker_death_detail

BACKENDS = ("loky", "dask", "threading", "multiprocessing")
DEFAULT_N_JOBS = 2


class LayoutProblem(Problem):
    """The study as pymoo sees it: n_var reals in the design bounds, minimised objectives
    (-accessibility, -visibility, rula, fatigue, those of the study), constraints G <= 0 (the
    study's, then the reach constraint: ``Study.constraint_names``); a study without any gets the
    internal one "evaluation succeeded" (0, or 1 for a failed design), so that NSGA-II sees
    failures as infeasible."""

    def __init__(self, study: Study, evaluator: Evaluator) -> None:
        self.study = study
        self.evaluator = evaluator
        n_constr = len(study.constraint_names)
        self.internal_constraint = not n_constr
        super().__init__(n_var=len(study.space), n_obj=len(study.objectives),
                         n_ieq_constr=n_constr or 1, xl=study.space.xl, xu=study.space.xu)

    def _evaluate(self, X, out, *args, **kwargs):
        F, G, failed = self.evaluator.evaluate(np.atleast_2d(X))
        out["F"] = F
        out["G"] = failed.astype(float)[:, None] if self.internal_constraint else G


def _task(study: Study, x: np.ndarray, seed: int) -> object:
    """One design in a worker: its DesignResult, or a DesignFailure if the study's code raised."""
    start = time.perf_counter()
    try:
        return evaluate_design(study, x, seed)
    except Exception as exc:   # the study's code failed for this design: a result to archive, not a crash
        return design_failure(study, x, exc, time.perf_counter() - start)


def cpu_count() -> int:
    """The CPUs this process may run on."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):
        return max(os.cpu_count() or 1, 1)


def capped_n_jobs(n_jobs: int | None, backend: str | None) -> int | None:
    """``--n-jobs`` at most the CPU count (a warning on stderr when it was more); a dask cluster's
    workers are its own."""
    if n_jobs is None or backend == "dask":
        return n_jobs
    cpus = cpu_count()
    if n_jobs == -1:
        return cpus
    if n_jobs > cpus:
        print(f"warning: --n-jobs {n_jobs} is more than the {cpus} CPUs here: using {cpus} workers", file=sys.stderr)
        return cpus
    return n_jobs


def _decoded(study: Study, x: np.ndarray) -> dict:
    try:
        return study.space.decode(x)
    except Exception:              # the design cannot even be decoded: keep the raw vector
        return {name: float(v) for name, v in zip(study.space.names, x, strict=False)}


class Evaluator:
    """Evaluate batches of designs, in parallel, through the archive.

    Parameters
    ----------
    study : Study; seed : the study seed
    archive : Archive or None
    n_jobs : workers; None: an enclosing ``joblib.parallel_config``'s, else 2
    backend : joblib backend name; None: an enclosing config's, else "loky"
    on_result : callback(result) after each completed evaluation (progress bars); a failed
        design's DesignFailure too
    max_worker_restarts : how many times in a run a dead worker's designs go to a fresh pool
    fail_fast : raise ``moo.search.faults.DesignFailed`` at the first failed design (it is archived first)
    retry_failed : evaluate designs archived as failed again (once each), instead of re-using the failure
    compile_first : evaluate the first design to compute alone, on the pool, before the others: on a
        first run numba then compiles the kernels once, in that worker, and the other workers load
        them from its cache instead of compiling the same kernels at the same time (dask's workers
        keep their own caches: ignored there). Results are the same either way.
    """

    def __init__(self, study: Study, seed: int, archive: Archive | None = None, n_jobs: int | None = None,
                 backend: str | None = None, on_result: Callable | None = None, *, max_worker_restarts: int = 3,
                 fail_fast: bool = False, retry_failed: bool = False, compile_first: bool = False) -> None:
        from joblib.parallel import get_active_backend

        if n_jobs is not None and (not is_int(n_jobs) or n_jobs == 0 or n_jobs < -1):
            raise fail("n_jobs", n_jobs, "expected a positive number of workers, or -1 for all cores")
        if backend is not None and backend not in BACKENDS:
            raise fail("backend", backend, "allowed: " + ", ".join(BACKENDS))
        if not is_int(max_worker_restarts) or max_worker_restarts < 0:
            raise fail("max_worker_restarts", max_worker_restarts, "expected an integer >= 0")
        _, configured_jobs = get_active_backend()
        self.study, self.seed, self.archive = study, int(seed), archive
        self.n_jobs = n_jobs if n_jobs is not None else (None if configured_jobs is not None else DEFAULT_N_JOBS)
        self.backend = backend
        self.on_result = on_result
        self.generation = 0
        self.n_computed = 0
        self.n_reused = 0
        self.max_worker_restarts = int(max_worker_restarts)
        self.fail_fast, self.retry_failed = bool(fail_fast), bool(retry_failed)
        self.compile_first = bool(compile_first) and backend != "dask"
        self.feasible: set = set()      # keys of the designs that met every constraint (for the progress lines)
        self.failures: dict = {}        # {key: DesignFailure} of the designs that failed in this run
        # {key: number}: each distinct design in the order the search first asked for it, from 1 (the
        # archive's id; the same on any number of workers, and when a resume replays the run)
        self.numbers: dict = {}
        # {key: DesignResult} of every design evaluated here, without an archive (what run_study returns)
        self.results: dict = {}
        self.n_worker_deaths = 0
        self._retried: set = set()

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F, G) of the designs X (P, n_var): minimised objectives and the study's constraints;
        a failed design has ``moo.search.faults.penalty``'s."""
        F, G, _ = self.evaluate(X)
        return F, G

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F, G, failed) of the designs X (P, n_var); ``failed`` (P,) bool marks the designs whose
        evaluation raised (now or in an archived run)."""
        space = self.study.space
        X = np.array([space.canonical(x) for x in X])
        keys = [x_key(x) for x in X]
        for k in keys:
            self.numbers.setdefault(k, len(self.numbers) + 1)
        known = self.archive.lookup(keys) if self.archive is not None else {}
        self._check_known(known)
        failed = (self.archive.failed(k for k in keys if k not in known) if self.archive is not None else set())
        failed |= {k for k in keys if k in self.failures and k not in known}
        todo = {}
        for k, x in zip(keys, X, strict=True):
            if k in known or k in todo:
                continue
            if k in failed and (not self.retry_failed or k in self._retried):
                continue
            if k in failed:
                self._retried.add(k)
                failed.discard(k)
            todo[k] = x
        self.n_reused += sum(k in known or k in failed for k in keys)
        self._evaluate_all(todo, known, failed)
        bad_F, bad_G = penalty(self.study)
        F = np.array([bad_F if k in failed else known[k][0] for k in keys])
        G = np.array([bad_G if k in failed else known[k][1] for k in keys]).reshape(len(keys), -1)
        self.feasible.update(k for k, g in zip(keys, G, strict=True) if k not in failed and np.all(g <= 0))
        return F, G, np.array([k in failed for k in keys], dtype=bool)

    def _check_known(self, known: dict) -> None:
        """Archived (F, G) read back must have the study's lengths (``lookup`` checked they are finite)."""
        n_obj, n_con = len(self.study.objectives), len(self.study.constraint_names)
        for F, G in known.values():
            if F.shape != (n_obj,) or G.shape != (n_con,):
                raise fail("archive", str(self.archive.path), f"holds an evaluation with {F.size} objectives and "
                           f"{G.size} constraints, where the study has {n_obj} and {n_con}: it is not this "
                           "study's archive, or it was altered")

    def _evaluate_all(self, todo: dict, known: dict, failed: set) -> None:
        """Evaluate ``todo`` {key: x}; after a worker died, the designs not yet back again on a
        fresh pool (loky makes one), until ``max_worker_restarts`` is spent."""
        from joblib.externals.loky.process_executor import TerminatedWorkerError

        while todo:
            try:
                if self.compile_first:
                    first = next(iter(todo))
                    self._parallel({first: todo[first]}, known, failed, compile_beside=True)
                    todo.pop(first, None)
                    self.compile_first = False
                self._parallel(todo, known, failed)
            except TerminatedWorkerError as exc:
                self.n_worker_deaths += 1
                detail = worker_death_detail(exc)
                over = self.n_worker_deaths > self.max_worker_restarts
                if self.archive is not None:
                    self.archive.add_event(self.generation, "worker_died", detail, 0 if over else len(todo))
                if over:
                    set_aside = self._isolate(todo, known, failed, detail)
                    raise WorkerDeaths(self.n_worker_deaths, self.max_worker_restarts, detail, set_aside) from None

    def _isolate(self, todo: dict, known: dict, failed: set, detail: str) -> int:
        """Past the retry limit: evaluate each design still in flight alone, in a worker of its own,
        so that a design that kills its worker is archived as failed (a resume moves past it)
        and the others are archived as usual. Returns how many were set aside (none on dask,
        whose workers are the cluster's)."""
        if self.backend == "dask" or self.archive is None:
            return 0
        from joblib.externals.loky import get_reusable_executor
        from joblib.externals.loky.process_executor import TerminatedWorkerError

        set_aside = 0
        for x in list(todo.values()):
            start = time.perf_counter()
            try:
                result = get_reusable_executor(max_workers=1).submit(_task, self.study, x, self.seed).result()
            except TerminatedWorkerError as exc:
                why = worker_death_detail(exc)
                result = DesignFailure(
                    x=np.asarray(x, dtype=float), design=_decoded(self.study, x),
                    message=f"WorkerDied: its worker process died while evaluating it, alone ({why}; the run's "
                            f"workers had died {self.n_worker_deaths} times: {detail})",
                    traceback="", seconds=time.perf_counter() - start)
                set_aside += 1
            self._collect([result], todo, known, failed, fail_fast=False)
        return set_aside

    def _parallel(self, todo: dict, known: dict, failed: set, compile_beside: bool = False) -> None:
        """Evaluate ``todo`` on the pool; with ``compile_beside`` (the first design of a first
        run, alone) a second worker meanwhile compiles the kernels from the other end
        (``kinematics.compiled.compile_planned``)."""
        from contextlib import nullcontext

        from joblib import Parallel, delayed, parallel_config

        if todo:
            jobs = [delayed(_task)(self.study, x, self.seed) for x in list(todo.values())]
            if compile_beside and self._pool_size() > 1:
                jobs.append(delayed(compile_planned)())
            # joblib 1.6's Parallel(backend="dask") passes nesting_level to its tasks and fails;
            # the same backend through parallel_config works.
            dask = self.backend == "dask"
            context = parallel_config(backend="dask") if dask else nullcontext()
            with context:
                parallel = Parallel(n_jobs=None if dask else self.n_jobs, backend=None if dask else self.backend,
                                    return_as="generator_unordered")
                self._collect(parallel(jobs), todo, known, failed)

    def _pool_size(self) -> int:
        """How many worker processes ``_parallel`` runs on (1 for threads: numba compiles under
        one lock, so a second thread cannot compile beside the first)."""
        from joblib.parallel import get_active_backend

        if self.backend == "threading":
            return 1
        backend, n_jobs = get_active_backend()
        if self.n_jobs is None and "Thread" in type(backend).__name__:
            return 1
        n_jobs = self.n_jobs if self.n_jobs is not None else n_jobs
        return cpu_count() if n_jobs in (None, -1) else max(int(n_jobs), 1)

    def _collect(self, results, todo: dict, known: dict, failed: set, *, fail_fast: bool | None = None) -> None:
        """Archive each result (or failure) as it completes; it leaves ``todo``."""
        for result in results:
            if isinstance(result, int):     # compile_planned's count: no design
                continue
            k = x_key(result.x)
            todo.pop(k, None)
            if isinstance(result, DesignFailure):
                failed.add(k)
                self.failures[k] = result
                if self.archive is not None:
                    self.archive.put_failure(self.generation, result)
            else:
                known[k] = (result.F, result.G)
                self.failures.pop(k, None)
                if self.archive is None:
                    self.results[k] = result
                else:
                    self.archive.put(self.generation, result, self.numbers.get(k))
                    if k in self._retried:
                        self.archive.forget_failure(k)
            self.n_computed += 1
            if self.on_result is not None:
                self.on_result(result)
            if (self.fail_fast if fail_fast is None else fail_fast) and isinstance(result, DesignFailure):
                raise DesignFailed(result)
