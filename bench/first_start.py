"""The first start: `cedo run STUDY --quick` with an empty numba cache, then with the one it filled.

Run from the repository root:  python -m bench.first_start [--study workstation] [--repeat 1] [--seed 1]

Each run is a subprocess of its own (`cedo run STUDY --quick --seed S --no-progress`, into a new
results folder), with ``NUMBA_CACHE_DIR`` set to a fresh temporary folder for the cold run and to
the same folder, now filled, for the warm one. With ``--repeat N`` the pair is run N times, each
with its own fresh cache, and the medians are compared. Prints each pair, the medians, the ratio
cold / warm and how many kernel specialisations the cold run compiled (numba's ``.nbi`` index files
and ``.nbc`` data files in the cache), then one JSON line. Issue 25 asks for a ratio of at most 1.5.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _cedo_run(study: str, seed: int, out: Path, cache: Path) -> tuple[float, str]:
    """Wall seconds of one `cedo run --quick` and what it printed (stdout, then stderr)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    command = [sys.executable, "-c", "import sys; from moo.cli import main; sys.exit(main())",
               "run", study, "--quick", "--seed", str(seed), "--out", str(out), "--no-progress"]
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode:
        raise SystemExit(f"cedo run failed ({done.returncode}):\n{done.stderr}")
    return seconds, done.stdout + done.stderr


def _count(cache: Path, suffix: str) -> int:
    return sum(1 for _ in cache.rglob("*" + suffix))


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", default="workstation")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=1, help="cold/warm pairs, each with a fresh cache")
    args = parser.parse_args(argv)
    cold, warm, indexes, data = [], [], [], []
    with tempfile.TemporaryDirectory(prefix="cedo-first-start-") as tmp:
        for i in range(args.repeat):
            cache = Path(tmp) / f"numba-cache-{i}"
            cache.mkdir()
            c, said = _cedo_run(args.study, args.seed, Path(tmp) / f"cold-{i}", cache)
            indexes.append(_count(cache, ".nbi"))
            data.append(_count(cache, ".nbc"))
            w, _ = _cedo_run(args.study, args.seed, Path(tmp) / f"warm-{i}", cache)
            cold.append(c)
            warm.append(w)
            said = "said it compiles" if "compiling cedo's kernels" in said else "no compile note"
            print(f"pair {i + 1}: cold {c:6.1f} s   warm {w:6.1f} s   ratio {c / w:4.2f}   "
                  f"({indexes[-1]} kernels, {data[-1]} specialisations compiled; {said})", flush=True)
    c, w = statistics.median(cold), statistics.median(warm)
    print(f"{args.study} --quick: cold {c:.1f} s, warm {w:.1f} s (medians of {args.repeat}), ratio {c / w:.2f}")
    record = {"study": args.study, "seed": args.seed, "repeat": args.repeat, "cold_seconds": cold,
              "warm_seconds": warm, "cold_median": c, "warm_median": w, "ratio": c / w,
              "kernels": indexes, "specialisations": data, "cpus": os.cpu_count()}
    print(json.dumps(record))
    return record


if __name__ == "__main__":
    main()
