"""Run a study's search: archive every evaluation, checkpoint every generation, resume.

``run_study(study, seed, pop_size, n_gen, n_jobs, out)`` drives the study's pymoo algorithm
(:mod:`moo.search.algorithms`) through its ask-and-tell interface so that every evaluation goes
through the archive. A run is a pure function of (study, seed, pop_size, n_gen, algorithm): the
algorithm draws from its own seeded Generator and each design's evaluation from its own
SeedSequence, so the front is the same on any number of workers or backend. ``resume(out)``
replays the run from its archive: archived designs are read back, not recomputed, and the
replay reaches the same final front as an uninterrupted run. The results folder is described in
:mod:`moo.search.results`.

A run or a resume with a folder holds the folder's lock (:mod:`moo.search.lock`) for its whole life, so
one folder has one writer. At the start a run stores in the archive's meta the study's record
(``moo.summary``: what the report reads) and its definition's fingerprint (``moo.definition``);
a resume refuses a study whose definition changed since, naming what changed.

A design that fails in the study's code is archived and counted as infeasible, and the run goes
on (``fail_fast=True`` stops it); a dead worker's designs are evaluated again on a fresh pool,
up to ``max_worker_restarts`` times; an interrupt stops the run with everything completed
committed. A run that stops raises ``moo.search.faults.RunStopped`` or ``moo.search.faults.Interrupted``,
whose message names the command that continues it (:mod:`moo.search.faults`).
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import sqlite3
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from kinematics.compiled import kernels_cached
from kinematics.errors import InputError, check_choice, check_int, fail

from ..definition import check_same_definition, fingerprint
from ..design_scene import check_targets
from ..folder import check_folder
from ..study import DesignResult, Study
from ..summary import study_record
from .algorithms import ALGORITHMS, build_algorithm
from .archive import ARCHIVE, Archive
from .faults import (
    DesignFailed,
    Interrupted,
    RunStopped,
    WorkerDeaths,
    add_to_study_json,
    describe_design,
    interrupted,
    stopped,
)
from .indicators import hypervolume, natural, non_dominated
from .loader import study_for_folder, study_reference
from .lock import LOCK, FolderLock
from .problem import Evaluator, LayoutProblem
from .results import StudyResult, result_from_archive, save, versions


def _one_writer(func: Callable) -> Callable:
    """Hold the lock of the results folder ``out`` (if any) while ``func`` runs."""
    signature = inspect.signature(func)

    @functools.wraps(func)
    def locked(*args, **kwargs):
        bound = signature.bind(*args, **kwargs).arguments
        out = bound.get("out")
        if out is None:
            return func(*args, **kwargs)
        before = _folder_state(Path(out), bool(bound.get("_resume")))
        with FolderLock(out, command="cedo " + ("resume" if bound.get("_resume") else "run")):
            try:
                return func(*args, **kwargs)
            except RunStopped:
                raise           # its message names the folder to resume, even with no evaluation
            except Exception:   # bad settings or the study's code, before anything was archived
                discard_empty_run(Path(out), before)    # under the lock: nobody else writes there
                raise

    return locked


def _folder_state(out: Path, resuming: bool) -> tuple[bool, bool] | None:
    """(the folder existed, its archive existed) before a run; None for a resume, whose
    archive is the run's and never discarded."""
    if resuming:
        return None
    return out.exists(), (out / ARCHIVE).exists()


def discard_empty_run(out: Path, before: tuple[bool, bool] | None) -> None:
    """After a run that stopped: if it archived nothing (no evaluation, no failure), remove the
    archive it made, and the folder too when the run made it and it holds nothing else (the
    lock file aside). ``before`` is what existed before the run (None: a resume, kept); a
    folder or an archive that existed before the run is never removed."""
    if before is None or before[1] or not (out / ARCHIVE).is_file():
        return
    try:
        with Archive(out / ARCHIVE) as archive:
            empty = archive.count() == 0 and not archive.failures()
    except (InputError, sqlite3.Error, OSError):     # unreadable: left for the user to see
        return
    if not empty:
        return
    for suffix in ("", "-wal", "-shm", "-journal"):
        (out / (ARCHIVE + suffix)).unlink(missing_ok=True)
    if not before[0] and all(p.name == LOCK for p in out.iterdir()):
        (out / LOCK).unlink(missing_ok=True)     # a holder's descriptor stays valid until it releases
        with contextlib.suppress(OSError):
            out.rmdir()


@_one_writer
def run_study(study: Study, seed: int = 1, pop_size: int = 20, n_gen: int = 10, n_jobs: int | None = None,
              out: str | Path | None = None, *, backend: str | None = None, progress: bool = False,
              study_ref: str | None = None, max_worker_restarts: int = 3, fail_fast: bool = False,
              retry_failed: bool = False, log: TextIO | None = None, algorithm: str | None = None,
              _resume: bool = False) -> StudyResult:
    """Search the study's design space with its algorithm (``Study.algorithm``; pymoo's, built by
    :mod:`moo.search.algorithms`).

    Parameters
    ----------
    study : Study
    seed : int, the study seed (the algorithm and every evaluation derive from it)
    pop_size, n_gen : population size (designs a generation) and number of generations
    n_jobs : workers (default 2, or an enclosing joblib.parallel_config's)
    out : results folder (archive, front.csv, study.json); None keeps nothing on disk (the result
        holds every evaluated design all the same, numbered as the archive would number them)
    backend : joblib backend ("loky" default, "dask" inside a Dask client)
    progress : print progress bars on stderr
    study_ref : how to load the study again ("module:STUDY" or "file.py:STUDY"), for resume
    max_worker_restarts : how many times a dead worker's designs are evaluated again on a fresh
        pool before the run stops (``moo.search.faults.RunStopped``)
    fail_fast : stop at the first design that fails in the study's code (``RunStopped``) instead
        of archiving it as infeasible and going on
    retry_failed : evaluate designs the archive holds as failed again (for resume)
    log : a stream for plain progress lines (``cedo run`` without a terminal): one a generation
        (evaluations, feasible designs, hypervolume, elapsed time), and a note before the first
        generation when numba's cache is cold and the kernels compile first
    algorithm : one of ``moo.search.algorithms.ALGORITHMS``; None: the study's

    On a first run (numba's cache cold, ``kinematics.compiled``), the first design is evaluated
    alone, in one worker, before the others: the kernels compile once instead of once a worker
    at the same time, and the other workers load them from the cache.

    The search writes the archive, ``front.csv`` and ``study.json`` only; the plots and
    ``report.html`` are the report's (``moo.report.outputs``: ``cedo run`` writes them after
    the search, and ``run_and_report`` does both for Python users).

    A run that stops before it archived anything (no evaluation, no failure) removes the empty
    archive, and the folder if the run made it; a folder that held anything before is kept.

    Returns
    -------
    StudyResult
    """
    from pymoo.core.evaluator import Evaluator as PymooEvaluator

    if not isinstance(study, Study):
        raise fail("study", study, "expected a moo.study.Study")
    check_targets(study)
    seed = check_int("seed", seed, low=0)
    pop_size = check_int("pop_size", pop_size, low=2)
    n_gen = check_int("n_gen", n_gen, low=1)
    algorithm = check_choice("algorithm", study.algorithm if algorithm is None else algorithm, ALGORITHMS)
    start = time.perf_counter()
    out_path = None if out is None else Path(out)
    archive = None
    config = {"pop_size": pop_size, "n_gen": n_gen, "algorithm": algorithm, "n_jobs": n_jobs, "backend": backend,
              "study_ref": study_ref or study_reference(study), "objectives": list(study.objectives)}
    if out_path is not None:
        if out_path.exists() and not out_path.is_dir():
            raise fail("out", str(out_path), "expected a directory (it exists and is a file)")
        out_path.mkdir(parents=True, exist_ok=True)
        check_folder(out_path)
        archive = Archive(out_path / ARCHIVE)
        meta = archive.meta()
        if meta and not _resume and archive.count():
            archive.close()
            raise fail("out", str(out_path),
                       "already holds a run: resume it with 'cedo resume', or choose another folder")
        if meta and _resume and (meta.get("seed") != seed or meta.get("config", {}).get("pop_size") != pop_size
                                 or meta.get("config", {}).get("algorithm", "nsga2") != algorithm):
            archive.close()
            raise fail("out", str(out_path), "holds a run with other settings than these")
        if meta and _resume:
            try:
                check_same_definition(meta.get("definition"), study, "resume", out_path)
            except Exception:
                archive.close()
                raise
        archive.set_meta(study=study.name, seed=seed, config=config, versions=versions(),
                         study_record=study_record(study, config["study_ref"]), definition=fingerprint(study))

    bars = _Progress(n_gen, pop_size) if progress else None
    cold = not kernels_cached()
    if log is not None and cold:
        print("compiling cedo's kernels (first run only, about a minute)...", file=log, flush=True)
    evaluator = Evaluator(study, seed, archive, n_jobs=n_jobs, backend=backend,
                          on_result=None if bars is None else bars.evaluated,
                          max_worker_restarts=max_worker_restarts, fail_fast=fail_fast, retry_failed=retry_failed,
                          compile_first=cold)
    problem = LayoutProblem(study, evaluator)
    algorithm = build_algorithm(algorithm, pop_size, len(study.objectives))
    algorithm.setup(problem, termination=("n_gen", n_gen), seed=seed, verbose=False)
    history = []
    try:
        generation = 0
        while algorithm.has_next():
            generation += 1
            evaluator.generation = generation
            t0 = time.perf_counter()
            pop = algorithm.ask()
            PymooEvaluator().eval(problem, pop)
            algorithm.tell(infills=pop)
            Fpop = algorithm.pop.get("F")
            front = algorithm.opt.get("F")
            entry = {"generation": generation, "n_evaluations": evaluator.n_computed + evaluator.n_reused,
                     "front_size": int(len(front)), "hypervolume": hypervolume(study, front),
                     "seconds": time.perf_counter() - t0}
            history.append(entry)
            if archive is not None:
                archive.checkpoint(generation, algorithm.pop.get("X"), Fpop, entry["n_evaluations"], entry["seconds"])
            if bars is not None:
                bars.generation(entry)
            if log is not None:
                print(f"generation {generation}/{n_gen}: {entry['n_evaluations']} evaluations, "
                      f"{len(evaluator.feasible)} feasible, hypervolume {entry['hypervolume']:.4f}, "
                      f"{time.perf_counter() - start:.1f} s", file=log, flush=True)
    except KeyboardInterrupt as exc:        # SIGINT, or SIGTERM as moo.search.faults.Interrupted
        _stop_workers()
        raise _interrupted(exc, archive, out_path, evaluator.generation) from None
    except (WorkerDeaths, DesignFailed) as exc:
        n = archive.count() if archive is not None else evaluator.n_computed
        if archive is not None:
            archive.close()
        raise stopped(exc, out_path, n) from None
    finally:
        if bars is not None:
            bars.close()
    if archive is not None:
        if not archive.count():
            _nothing_succeeded(archive, out_path)
        archive.close()
        result = result_from_archive(study, out_path)
        result = StudyResult(**{**result.__dict__, "history": history, "seconds": time.perf_counter() - start,
                                "versions": versions(), "config": config, "seed": seed})
        save(result)
        add_to_study_json(out_path)
        return result
    return _result_in_memory(study, seed, evaluator, history, config, time.perf_counter() - start)


def _result_in_memory(study: Study, seed: int, evaluator: Evaluator, history: list, config: dict,
                      seconds: float) -> StudyResult:
    """A run without a results folder: every design it evaluated (failed ones left out, as the
    archive keeps them apart), numbered as an archive would number them, so its front is the
    one ``cedo run`` finds for the same seed."""
    done = sorted(evaluator.results.items(), key=lambda item: evaluator.numbers[item[0]])
    if not done:
        first = next(iter(evaluator.failures.values()), None)
        raise RunStopped("every design failed in the study's code"
                         + (f"; the first: {first.message}" if first is not None else ""))
    results = [r for _, r in done]
    X = np.array([r.x for r in results], dtype=float)
    Fmin = np.array([r.F for r in results], dtype=float).reshape(len(results), -1)
    G = np.array([r.G for r in results], dtype=float).reshape(len(results), -1)
    return StudyResult(study=study, seed=seed, X=X, F=natural(study, Fmin), G=G, front=non_dominated(Fmin, G),
                       designs=[dict(r.design) for r in results],
                       breakdowns=[[c.as_dict() for c in r.evaluation.cases] for r in results], history=history,
                       config=config, versions=versions(), seconds=seconds, out=None,
                       ids=np.array([evaluator.numbers[k] for k, _ in done], dtype=int))


def _stop_workers() -> None:
    """Shut the reusable loky pool down (an interrupt may come between two generations, while
    its workers idle; joblib kills them itself when it comes during one)."""
    from joblib.externals.loky import reusable_executor

    executor = reusable_executor._executor      # None when no pool was ever started
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)


def _interrupted(exc: KeyboardInterrupt, archive: Archive | None, out: Path | None,
                 generation: int) -> Interrupted:
    """Record the interrupt, close the archive (everything completed is committed), and the
    ``moo.search.faults.Interrupted`` that names the resume command."""
    n = 0
    if archive is not None:
        archive.add_event(generation, "interrupted", interrupted(exc, None, 0).signal_name, 0)
        n = archive.count()
        archive.close()
    return interrupted(exc, out, n)


def _nothing_succeeded(archive: Archive, out: Path) -> None:
    """Every design failed: a study that cannot evaluate at all, not a front."""
    failures = archive.failures()
    archive.close()
    first = failures[0] if failures else None
    what = f"; the first: design {describe_design(first['design'])}: {first['message']}" if first else ""
    raise RunStopped(f"every design failed in the study's code{what} ({len(failures)} failures are in {out}; "
                     f"fix the study, then run 'cedo resume {out} --retry-failed')",
                     first["traceback"] if first else None)


def resume(out: str | Path, *, study: Study | str | None = None, n_jobs: int | None = None,
           backend: str | None = None, progress: bool = False, max_worker_restarts: int = 3,
           fail_fast: bool = False, retry_failed: bool = False, log: TextIO | None = None) -> StudyResult:
    """Continue a killed run to the same final front, re-using every archived evaluation; archived
    failures are re-used too unless ``retry_failed``.

    Parameters
    ----------
    out : the run's results folder (locked while it resumes)
    study : the study's code: a Study, or a spec as ``cedo run`` takes (a built-in name,
        ``file.py``, ``module:ATTR``); None only for a built-in study the archive names, since a
        results folder's own reference is never imported (``moo.search.loader.study_for_folder``).
        Its definition must be the one the run recorded.
    n_jobs, backend, progress, max_worker_restarts, fail_fast, log : as for :func:`run_study`
        (n_jobs and backend default to the run's)
    retry_failed : evaluate the archived failed designs again

    Writes no report (``moo.report.outputs.resume_and_report`` does, as ``cedo resume``).
    """
    with FolderLock(out, command="cedo resume", create=False):
        study, ref, meta = study_for_folder(out, study, purpose="resume")
        config = meta["config"]
        # a run recorded before the algorithm was a setting was NSGA-II's
        return run_study(study, seed=int(meta["seed"]), pop_size=int(config["pop_size"]),
                         algorithm=config.get("algorithm", "nsga2"), n_gen=int(config["n_gen"]),
                         n_jobs=n_jobs if n_jobs is not None else config.get("n_jobs"),
                         backend=backend if backend is not None else config.get("backend"), out=Path(out),
                         progress=progress, study_ref=ref, max_worker_restarts=max_worker_restarts,
                         fail_fast=fail_fast, retry_failed=retry_failed, log=log, _resume=True)


class _Progress:
    """Two progress bars on stderr: generations and the evaluations of the current one."""

    def __init__(self, n_gen: int, pop_size: int) -> None:
        from tqdm import tqdm

        self.gens = tqdm(total=n_gen, desc="generations", unit="gen", position=0, file=sys.stderr)
        self.evals = tqdm(desc="evaluations", unit="design", position=1, file=sys.stderr)

    def evaluated(self, result: DesignResult) -> None:
        self.evals.update(1)

    def generation(self, entry: dict) -> None:
        self.gens.update(1)
        self.gens.set_postfix(front=entry["front_size"], hv=f"{entry['hypervolume']:.3f}")

    def close(self) -> None:
        self.evals.close()
        self.gens.close()
