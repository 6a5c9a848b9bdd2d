"""The command line's argument types and the option groups its commands share (``moo.cli``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from kinematics.errors import check_int

from .algorithm_names import ALGORITHMS


def int_at_least(low: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            return check_int("value", int(text), low=low)
        except ValueError:          # not an integer (int), or below low (InputError)
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None

    return parse


def n_jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value == 0 or value < -1:
        raise argparse.ArgumentTypeError(f"expected a positive number of workers or -1 (all cores), got {text!r}")
    return value


def tcp_port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a TCP port 1..65535 (0: any free one), got {text!r}")
    return value


def add_run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int_at_least(0), default=1, metavar="S",
                        help="the study seed; the same seed gives the same front on any number of workers (default 1)")
    parser.add_argument("--n-jobs", type=n_jobs, default=None, metavar="J",
                        help="parallel workers (default 2; -1: all cores; a dask cluster uses all its workers)")
    parser.add_argument("--pop-size", type=int_at_least(2), default=None, metavar="P",
                        help="population size, designs a generation (default: the study's)")
    parser.add_argument("--n-gen", type=int_at_least(1), default=None, metavar="G",
                        help="number of generations (default: the study's)")
    parser.add_argument("--algorithm", choices=ALGORITHMS, default=None,
                        help="the search algorithm (default: the study's; pymoo's NSGA-II, NSGA-III, SMS-EMOA or "
                             "AGE-MOEA2)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke test: the study's small population and few generations")
    parser.add_argument("--out", default=None, metavar="DIR", help="results folder (default results/STUDY_NAME)")
    add_backend_options(parser)
    add_progress_option(parser)
    add_fault_options(parser)


def add_fault_options(parser: argparse.ArgumentParser, *, resume: bool = False) -> None:
    parser.add_argument("--max-worker-restarts", type=int_at_least(0), default=3, metavar="N",
                        help="how many times the designs of a worker that died are evaluated again on a fresh "
                             "worker before the run stops (default 3)")
    parser.add_argument("--fail-fast", action="store_true",
                        help="stop at the first design that fails in the study's code (default: archive it as "
                             "infeasible and go on)")
    parser.add_argument("--debug", action="store_true", help="print tracebacks: of the first failed design, and of an "
                        "error in the study's code")
    if resume:
        parser.add_argument("--retry-failed", action="store_true",
                            help="evaluate the designs archived as failed again (default: re-use the failures)")


def add_backend_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", choices=("loky", "dask"), default="loky",
                        help="joblib backend: local processes (loky, default) or a dask cluster")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="the dask scheduler's address, e.g. tcp://scheduler:8786 (with --backend dask)")


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bars on stderr (default: when stderr is a terminal; else one line a generation)")
