"""Benchmark: a run's report (plots, design pictures, report.html) drawn in one process against
the design pictures drawn on two worker processes beside it.

Run from the repository root:  python -m bench.report [--folder OUT] [--rounds 3]

Without ``--folder`` it first runs the main job (``workstation``, seed 1, 24 x 2 designs on 2
workers) into a temporary folder, so that the report has the main job's selected designs to
re-plan and draw (knee, extremes). Then, ``--rounds`` times, in turns: ``make_plots(n_jobs=1)`` +
``write_report`` into one copy of the folder and ``make_plots(n_jobs=2)`` + ``write_report`` into
another, each timed from the start to report.html written. The pictures of both are compared byte
for byte (the same re-plan, the same drawing). Prints each round, the medians and their ratio,
then one JSON line. The machine is shared: read the ratio, not the seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run_main_job(out: Path) -> None:
    command = [sys.executable, "-c", "import sys; from moo.cli import main; sys.exit(main())", "run", "workstation",
               "--seed", "1", "--pop-size", "24", "--n-gen", "2", "--out", str(out), "--no-progress"]
    subprocess.run(command, check=True, capture_output=True)


def _report(folder: Path, n_jobs: int) -> float:
    from moo.report.again import forget
    from moo.report.plots import make_plots
    from moo.report.report import write_report
    from moo.search.loader import load_study
    from moo.search.results import result_from_archive

    forget()        # each side evaluates its designs again, as a report of its own would
    start = time.perf_counter()
    result = result_from_archive(load_study("studies.workstation"), folder)
    write_report(result, plots=make_plots(result, n_jobs=n_jobs))
    return time.perf_counter() - start


def _pictures(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((folder / "plots").glob("design_*.png"))}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, help="a finished run's results folder (default: run the main job)")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    times: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="cedo-bench-report-") as tmp:
        source = args.folder
        if source is None:
            source = Path(tmp) / "run"
            _run_main_job(source)
        copies = {}
        for n in (1, 2):
            copies[n] = Path(tmp) / f"report-{n}"
            shutil.copytree(source, copies[n], ignore=shutil.ignore_patterns("*.lock", "report.html", "plots"))
        for r in range(args.rounds):
            for n in ((1, 2) if r % 2 == 0 else (2, 1)):
                times[n].append(_report(copies[n], n))
            print(f"round {r + 1}: one process {times[1][-1]:5.1f} s   pictures on 2 workers {times[2][-1]:5.1f} s",
                  flush=True)
        same = _pictures(copies[1]) == _pictures(copies[2])
    one, two = statistics.median(times[1]), statistics.median(times[2])
    print(f"report: one process {one:.1f} s, pictures on 2 workers {two:.1f} s (medians of {args.rounds}): "
          f"{one / two:.2f}x; pictures identical: {same}")
    record = {"one_process": times[1], "two_workers": times[2], "median_one": one, "median_two": two,
              "ratio": one / two, "pictures_identical": same, "cpus": os.cpu_count()}
    print(json.dumps(record))
    return record


if __name__ == "__main__":
    main()
