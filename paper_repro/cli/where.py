"""``paper-repro where LABEL``: the paper's statement a ``\\label`` names (:mod:`paper_repro.paper.source`)."""

from __future__ import annotations

import argparse

HELP = "print the paper's statement a label names (eq:u, theorem:free_disturbances, ...)"


def add_parser(subparsers) -> argparse.ArgumentParser:
    w = subparsers.add_parser("where", help=HELP)
    g = w.add_mutually_exclusive_group(required=True)
    g.add_argument("label", nargs="?", help="a \\label of the paper's LaTeX source, e.g. eq:MLF_LMI")
    g.add_argument("--list", action="store_true", help="list every label with its line and environment")
    w.set_defaults(func=run)
    return w


def run(args: argparse.Namespace) -> int:
    from ..paper.source import labels, where  # the application, when the command runs (docs/architecture.md)

    if args.list:
        for label in labels():
            s = where(label)
            print(f"{label}\tline {s.line}\t{s.environment}" + ("" if s.number is None else f" {s.number}"))
        return 0
    print(where(args.label).render())
    return 0
