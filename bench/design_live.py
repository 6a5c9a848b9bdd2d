"""Benchmark: ``cedo design``'s time from a slider move to new scores, on the main job.

Run from the repository root:  python -m bench.design_live [--moves 24] [--seed 1] [--workers 2]
                                   [--baseline COMMIT | --baseline-tree PATH | --no-baseline]

Each side is a subprocess holding a live design session of the main job (``workstation``, what
``cedo run`` runs) on ``--workers`` workers, its viser server started on the loopback and one
client connected over a real websocket (it reads and drops what the server sends), as a browser
would be. A move sets a slider's value through its GUI handle, which runs the session's own
callback (as a browser's message does), and is timed until the session has shown the new design:
the evaluation on the workers, the scene and the people redrawn, the scores in the panel.

The moves are seeded: single-variable changes of 1-10 mm (0.5-3 degrees for an angle) and, one in
four, a jump to anywhere in the variable's range, rounded to the slider's step. Then ``--drags``
drags: six positions 40 ms apart on one slider, timed from the last one (latest wins). The first
evaluation, made when the session starts (the workers' start-up, numba's cache loaded), is timed
apart. Both sides get the same moves, one move at a time in alternating order, so drift on a
shared machine hits both; both end on the same designs, and their scores are compared.

The other side is ``--baseline`` (default 4c7332c, main before issue 25's live design work),
checked out in a temporary git worktree (its numba cache then starts empty: its first evaluation
compiles), or an existing checkout given by ``--baseline-tree`` (warm once it has run). Prints
the figures, then exactly one JSON line. Issue 25 asks for a median of at most 1 s on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "4c7332c"
STUDY = "workstation"
TARGET_MEDIAN_S = 1.0
SMALL_M = (0.001, 0.010)        # [m] a small move
SMALL_DEG = (0.5, 3.0)          # [deg]
JUMP_SHARE = 0.25
DRAG_STEPS, DRAG_PAUSE_S = 6, 0.04
MARK = "@design_live "


# ---------------------------------------------------------------- one side
class Client:
    """A browser's websocket to the session's server: it says hello with a camera message (viser
    counts a client from then on) and drains what the server sends."""

    def __init__(self, server) -> None:
        import msgspec
        import viser
        from viser._messages import ViewerCameraMessage
        from websockets.sync.client import connect

        token = getattr(server, "cedo_token", None)
        self.ws = connect(f"ws://127.0.0.1:{server.get_port()}/" + (f"?cedo_token={token}" if token else ""),
                          subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
        self.received = 0
        threading.Thread(target=self._drain, daemon=True).start()
        hello = ViewerCameraMessage((1.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 1.0, 0.01, 100.0, 700, 1000,
                                    (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        self.ws.send(msgspec.msgpack.encode(hello.as_serializable_dict()))
        deadline = time.monotonic() + 30
        while not server.get_clients() and time.monotonic() < deadline:
            time.sleep(0.01)

    def _drain(self) -> None:
        try:
            while True:
                self.received += len(self.ws.recv())
        except Exception:      # the connection closed
            pass


class Side:
    """The measurement of one side: a started session, moved on request."""

    def __init__(self, workers: int, seed: int) -> None:
        import moo
        from moo.search.loader import resolve_study
        from moo.view.design import DesignSession

        t0 = time.perf_counter()
        self.session = DesignSession(resolve_study(STUDY)[0], workers=workers, seed=seed)
        self.session.start()
        self.client = Client(self.session.server)
        self.session.wait(timeout=1800)
        self.first_s = time.perf_counter() - t0
        self.code = str(Path(moo.__file__).parents[1])

    def move(self, name: str, value: float) -> dict:
        handle = self.session._gui[f"variable:{name}"]
        t0 = time.perf_counter()
        handle.value = value                   # runs the slider's callback, as a browser's update does
        shown = self.session.wait(timeout=600)
        return {"seconds": time.perf_counter() - t0, "request": shown.request, **self._scores(shown)}

    def drag(self, name: str, values: list) -> dict:
        handle = self.session._gui[f"variable:{name}"]
        for value in values[:-1]:
            handle.value = value
            time.sleep(DRAG_PAUSE_S)
        return self.move(name, values[-1])

    def _scores(self, shown) -> dict:
        return {"F": [float(f) for f in shown.result.F], "G": [float(g) for g in shown.result.G],
                "values": {k: float(v) for k, v in shown.values.items()}}

    def serve(self) -> None:
        """Answer JSON requests on stdin with one JSON line each."""
        print(MARK + json.dumps({"first_s": self.first_s, "code": self.code}), flush=True)
        for line in sys.stdin:
            ask = json.loads(line)
            if ask["kind"] == "move":
                print(MARK + json.dumps(self.move(ask["name"], ask["value"])), flush=True)
            else:
                print(MARK + json.dumps(self.drag(ask["name"], ask["values"])), flush=True)
        self.session.stop()


class Remote:
    """A side in a subprocess importing the code at ``path``."""

    def __init__(self, path: Path, workers: int, seed: int) -> None:
        env = dict(os.environ, PYTHONPATH=str(path))
        cmd = [sys.executable, str(Path(__file__).resolve()), "--side", "--workers", str(workers),
               "--seed", str(seed)]
        self.path = path
        self.proc = subprocess.Popen(cmd, cwd=path, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, text=True)
        self.hello = self._read()

    def _read(self) -> dict:
        while True:          # viser prints its banner on stdout: answers are the marked lines
            line = self.proc.stdout.readline()
            if not line:
                raise SystemExit(f"the side on {self.path} died")
            if line.startswith(MARK):
                return json.loads(line[len(MARK):])

    def ask(self, request: dict) -> dict:
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=120)


# ---------------------------------------------------------------- the moves
def slider_step(low: float, high: float) -> float:
    """The session's slider step (``moo.view.design``): a power of ten, >= 100 steps over the range."""
    return 10.0 ** math.floor(math.log10((high - low) / 100))


def plan_moves(n_moves: int, n_drags: int, seed: int) -> list[dict]:
    """The seeded requests: moves (small, or one in four a jump) from the middle of the space,
    then drags. Values are rounded to the slider's step and kept in bounds."""
    from moo.search.loader import resolve_study

    space = resolve_study(STUDY)[0].space
    values = space.decode(space.centre())
    rng = np.random.default_rng(seed)
    variables = list(space.variables)

    def rounded(var, value: float) -> float:
        step = slider_step(var.low, var.high)
        digits = max(0, -math.floor(math.log10(step)))
        return float(np.clip(round(round(value / step) * step, digits), var.low, var.high))

    def small(var, sign: float | None = None) -> float:
        """A move of a few mm (degrees) from the current value, down or up (``sign``: that way
        unless a bound is in the way), that changes the slider's value."""
        lo, hi = SMALL_DEG if var.unit == "deg" else SMALL_M
        for _ in range(100):
            way = rng.choice([-1.0, 1.0]) if sign is None else sign
            new = rounded(var, values[var.name] + way * rng.uniform(lo, hi))
            if new != values[var.name]:
                return new
            sign = None
        raise AssertionError(f"no small move of {var.name}")

    def jump(var) -> float:
        for _ in range(100):
            new = rounded(var, rng.uniform(var.low, var.high))
            if new != values[var.name]:
                return new
        raise AssertionError(f"no jump of {var.name}")

    requests = []
    for _ in range(n_moves):
        var = variables[rng.integers(len(variables))]
        jumps = bool(rng.random() < JUMP_SHARE)
        values[var.name] = jump(var) if jumps else small(var)
        requests.append({"kind": "move", "name": var.name, "value": values[var.name], "jump": jumps})
    for _ in range(n_drags):               # a drag goes one way (back at a bound)
        var, sign = variables[rng.integers(len(variables))], rng.choice([-1.0, 1.0])
        path = []
        for _ in range(DRAG_STEPS):
            values[var.name] = small(var, sign)
            path.append(values[var.name])
        requests.append({"kind": "drag", "name": var.name, "values": path, "jump": False})
    return requests


def p90(xs: list[float]) -> float:
    return float(np.percentile(xs, 90))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--moves", type=int, default=24, help="seeded slider moves")
    parser.add_argument("--drags", type=int, default=4, help="seeded drags (six positions each)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the moves and the study seed")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--baseline", default=BASELINE, help="the commit to compare with")
    parser.add_argument("--baseline-tree", type=Path, help="an existing checkout to compare with")
    parser.add_argument("--no-baseline", action="store_true", help="measure this tree only")
    parser.add_argument("--side", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.moves < 1 or args.drags < 0 or args.workers < 1:
        parser.error("--moves and --workers must be >= 1, --drags >= 0")
    if args.side:
        Side(args.workers, args.seed).serve()
        return

    requests = plan_moves(args.moves, args.drags, args.seed)
    temporary = None
    names = ["now"]
    paths = [ROOT]
    if not args.no_baseline:
        if args.baseline_tree is not None:
            base = args.baseline_tree.resolve()
        else:
            temporary = tempfile.TemporaryDirectory(prefix="cedo-baseline-")
            base = Path(temporary.name) / "tree"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(base),
                            args.baseline], check=True)
        names, paths = ["baseline", "now"], [base, ROOT]
    sides, runs = [], {n: [] for n in names}
    try:
        sides = [Remote(p, args.workers, args.seed) for p in paths]     # one at a time: their first starts
        for i, request in enumerate(requests):
            order = range(len(sides)) if i % 2 == 0 else reversed(range(len(sides)))
            for k in order:
                runs[names[k]].append(sides[k].ask(request))
    finally:
        for side in sides:
            side.close()
        if temporary is not None:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)
            temporary.cleanup()

    out: dict = {"study": STUDY, "workers": args.workers, "seed": args.seed, "moves": args.moves,
                 "drags": args.drags}
    print(f"cedo design on {STUDY}, {args.workers} workers: seconds from a slider move to new scores "
          f"({args.moves} moves, {args.drags} drags; a client connected over a websocket)")
    print(f"{'side':>9} {'median':>7} {'p90':>6} {'small':>6} {'jumps':>6} {'drags':>6} {'max':>6} {'first':>7}  code")
    for name, side in zip(names, sides, strict=True):
        r = runs[name]
        moves = [x["seconds"] for x, q in zip(r, requests, strict=True) if q["kind"] == "move"]
        smalls = [x["seconds"] for x, q in zip(r, requests, strict=True) if q["kind"] == "move" and not q["jump"]]
        jumps = [x["seconds"] for x, q in zip(r, requests, strict=True) if q["jump"]]
        drags = [x["seconds"] for x, q in zip(r, requests, strict=True) if q["kind"] == "drag"]
        fig = {"median_s": statistics.median(moves), "p90_s": p90(moves),
               "small_median_s": statistics.median(smalls) if smalls else None,
               "jump_median_s": statistics.median(jumps) if jumps else None,
               "drag_median_s": statistics.median(drags) if drags else None,
               "max_s": max(moves), "first_s": side.hello["first_s"]}
        def show(v):
            return f"{v:6.2f}" if v is not None else "     -"
        print(f"{name:>9} {fig['median_s']:7.2f} {fig['p90_s']:6.2f} {show(fig['small_median_s'])} "
              f"{show(fig['jump_median_s'])} {show(fig['drag_median_s'])} {fig['max_s']:6.2f} "
              f"{fig['first_s']:7.1f}  {side.hello['code']}")
        out[name] = {k: (None if v is None else round(v, 4)) for k, v in fig.items()}
    if len(names) == 2:
        a, b = runs["baseline"], runs["now"]
        paired = statistics.median(x["seconds"] / y["seconds"] for x, y in zip(a, b, strict=True))
        out["speedup"] = round(out["baseline"]["median_s"] / out["now"]["median_s"], 2)
        out["paired_speedup"] = round(paired, 2)
        out["same_scores"] = all(x["F"] == y["F"] and x["G"] == y["G"] and x["values"] == y["values"]
                                 for x, y in zip(a, b, strict=True))
        print(f"speed-up (ratio of medians) {out['speedup']:.2f}, paired {paired:.2f}; "
              f"same scores on every move: {out['same_scores']}")
    out["target_median_le_1s"] = out["now"]["median_s"] <= TARGET_MEDIAN_S
    print(f"target: median <= {TARGET_MEDIAN_S:g} s: " + ("met" if out["target_median_le_1s"] else "NOT MET"))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
