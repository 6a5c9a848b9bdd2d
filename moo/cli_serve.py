"""The commands of the browser tools: ``cedo view`` (the 3-D viewer of a results folder) and
``cedo design`` (a live design session), served on 127.0.0.1 until Ctrl-C (``moo.cli`` parses,
then imports this module)."""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path
from typing import Any

from kinematics.errors import fail

from .cli import say
from .folder import check_folder, check_out
from .search.loader import resolve_study, study_for_folder
from .view import Viewer
from .view.design import DesignSession


def _serve(tool: Any, port: int | None, banner: list[str], ended: str) -> int:
    """Start a browser tool (the viewer, a design session) on 127.0.0.1 and serve until Ctrl-C."""
    try:
        try:
            tool.start(port)
        except OSError as exc:       # the port is taken, or not ours to bind
            raise fail("port", port, f"cannot serve on 127.0.0.1 ({exc.strerror or exc})") from None
        for line in banner:
            say(line.replace("{url}", tool.url), flush=True)
        threading.Event().wait()
    except KeyboardInterrupt:        # Ctrl-C or SIGTERM: the normal end of a browser tool
        print(ended, file=sys.stderr)
    finally:
        tool.stop()
    return 0


def command_view(args: argparse.Namespace) -> int:
    """Serve the 3-D viewer of a results folder until Ctrl-C (re-planning needs the study's code)."""
    check_folder(Path(args.dir))
    study, _, _ = study_for_folder(Path(args.dir), args.study, purpose="view (re-planning the designs)")
    viewer = Viewer(args.dir, study)
    return _serve(viewer, args.port, [f"viewer of {args.dir}: " "{url} (Ctrl-C stops it)"], "viewer stopped")


def command_design(args: argparse.Namespace) -> int:
    """Serve a live design session of a study until Ctrl-C; it stores into --out."""
    study, ref = resolve_study(args.study)
    out = Path(args.out) if args.out is not None else Path("results") / study.name
    check_out(out)
    check_folder(out)
    session = DesignSession(study, out, seed=args.seed, workers=args.workers, study_ref=ref)
    banner = [f"design session of {study.name}: " "{url} (Ctrl-C stops it)",
              f"  starts from {session.origin}, seed {session.seed}; 'Store in archive' stores into {out}/"]
    return _serve(session, args.port, banner, "design session stopped")
