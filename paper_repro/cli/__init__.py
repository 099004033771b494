"""The command line: ``paper-repro design | simulate | audit | figures``.

Exit codes (DESIGN.md): 0 success; 2 bad input (unreadable or malformed file, wrong shapes,
non-finite numbers, uncontrollable mode, invalid option); 3 a hypothesis of the paper's theorems
fails for this input (no common G0, Gd not anti-Hurwitz at this mu, LMI infeasible at this rho);
1 anything else. Errors are one line on stderr, never a traceback for 2 or 3
(set PAPER_REPRO_DEBUG=1 to see the traceback of an unexpected error).

One module per command (``design``, ``simulate``, ``audit``, ``figures``), each with
``add_parser(subparsers)`` and ``run(args)``; a new command is a new module and one entry of
:data:`COMMANDS`. Heavy imports (cvxpy, sympy, matplotlib, scipy) happen inside ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from typing import Sequence

from ..errors import PaperReproError
from ._common import Parser

#: The commands, in the order ``--help`` lists them: each is the module ``paper_repro.cli.<name>``.
COMMANDS = ("design", "simulate", "audit", "figures")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="paper-repro", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"paper-repro {args.command}"
    try:
        return args.func(args)
    except PaperReproError as exc:
        print(f"{prog}: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return exc.exit_code
    except ModuleNotFoundError as exc:
        if not (exc.name or "").startswith("paper_repro."):
            raise
        print(f"{prog}: not built yet ({exc.name} is missing)", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001  (exit 1: anything unexpected, one line unless debugging)
        if os.environ.get("PAPER_REPRO_DEBUG"):
            traceback.print_exc()
        print(f"{prog}: unexpected error: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return 1


__all__ = ["COMMANDS", "build_parser", "main"]
