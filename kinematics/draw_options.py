"""The options of ``cedo show`` and ``python -m kinematics.draw``, apart from the drawing
(``kinematics.draw``) so that a command line builds its parser without loading the models."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``cedo show`` / ``python -m kinematics.draw``."""
    parser.add_argument("--out", default="results/show", help="folder for the PNG files (default results/show)")
    parser.add_argument("--mannequin", nargs="+", default=["F5", "F50", "M50", "M95"], metavar="CODE",
                        help="ANSUR II percentile codes, e.g. F5 M95 (default F5 F50 M50 M95)")
