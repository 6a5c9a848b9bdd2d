"""How fast the command line answers: `cedo --help`, `cedo run --help` and `cedo list`, against `python -c pass`.

Run from the repository root:  python -m bench.cli_start [--repeat 15]

Each command is a fresh subprocess (the `cedo` script next to this Python, else `python -m
moo.cli`); the commands take turns, round after round, so that a busy machine slows them
alike. Prints the median wall seconds of each, its ratio to `python -c pass` (the interpreter's
own start) and the modules that `import moo.cli` spends most in (`python -X importtime`), then
one JSON line. Issue 25 asks for `cedo --help` under 1 s.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _cedo() -> list[str]:
    script = Path(sys.executable).with_name("cedo")
    if script.is_file():
        return [str(script)]
    found = shutil.which("cedo")
    return [found] if found else [sys.executable, "-m", "moo.cli"]


def _seconds(command: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr}")
    return seconds


def _slowest_imports(n: int = 5) -> list[tuple[str, float]]:
    """(module, cumulative seconds) of the imports made by `moo.cli` and its packages (one
    level down in `-X importtime`'s tree) that take longest."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-c", "import moo.cli"], capture_output=True, text=True)
    rows = []
    for line in done.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|")
        depth = (len(name) - len(name.lstrip()) - 1) // 2
        if cumulative.strip().isdigit() and depth == 1:
            rows.append((name.strip(), int(cumulative) / 1e6))
    return sorted(rows, key=lambda r: -r[1])[:n]


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="rounds (each runs every command once)")
    args = parser.parse_args(argv)
    cedo = _cedo()
    commands = {"python -c pass": [sys.executable, "-c", "pass"], "cedo --help": [*cedo, "--help"],
                "cedo run --help": [*cedo, "run", "--help"], "cedo list": [*cedo, "list"]}
    times: dict[str, list[float]] = {name: [] for name in commands}
    for command in commands.values():           # one untimed round: the files in the page cache
        _seconds(command)
    for _ in range(args.repeat):
        for name, command in commands.items():
            times[name].append(_seconds(command))
    median = {name: statistics.median(t) for name, t in times.items()}
    base = median["python -c pass"]
    print(f"{args.repeat} rounds, medians (min-max), ratio to python -c pass; cedo = {' '.join(cedo)}")
    for name, t in times.items():
        print(f"  {name:16s} {median[name]:6.3f} s  ({min(t):.3f}-{max(t):.3f})  x{median[name] / base:5.1f}")
    slowest = _slowest_imports()
    print("import moo.cli spends most in: " + ", ".join(f"{m} {s:.3f} s" for m, s in slowest))
    record = {"bench": "cli_start", "repeat": args.repeat, "python_pass_s": round(base, 4),
              "help_s": round(median["cedo --help"], 4), "run_help_s": round(median["cedo run --help"], 4),
              "list_s": round(median["cedo list"], 4), "help_ratio": round(median["cedo --help"] / base, 2),
              "list_ratio": round(median["cedo list"] / base, 2), "slowest_imports": slowest}
    print(json.dumps(record))
    return record


if __name__ == "__main__":
    main()
