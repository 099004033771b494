"""The command line: ``paper-repro design | simulate | repair | audit | figures | where``.

Exit codes: 0 success; 2 bad input (unreadable or malformed file, wrong shapes, non-finite or
out-of-range numbers, uncontrollable mode, invalid option, unwritable output path); 3 a hypothesis
of the paper's theorems fails for this input (no common G0, Gd not anti-Hurwitz at this mu,
mu < -1, LMI infeasible at this rho, a design file that fails re-verification); 4 a run that did
not complete (non-finite state, divergence, a step or time cap reached before t_final without
settling), whose results are still written; 1 anything unexpected; 130 stopped by Ctrl-C (SIGINT) or
SIGTERM, at any stage (:mod:`.cli._interrupt`; a stopped ``simulate`` still writes the samples
computed so far); 141 the reader of stdout closed it. Errors are one line on stderr, never a
traceback for 2-4 or 130 (set PAPER_REPRO_DEBUG=1 to see the traceback of an unexpected error).

One module per command (``design``, ``simulate``, ``repair``, ``audit``, ``figures``, ``where``), each with
``add_parser(subparsers)`` and ``run(args)``; a new command is a new module and one entry of
:data:`COMMANDS`. A command checks its options and input files first, with the light
:mod:`paper_repro.validation`, and imports the heavy modules (cvxpy, sympy, scipy, matplotlib)
only then, so that ``--help``, ``--version`` and a bad-input error answer at once. This module itself
imports the standard library only, so that the interrupt handlers are set before anything heavy loads.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from typing import Sequence

# One BLAS thread unless the caller chose (before numpy is first imported, below): the package's
# matrices are at most ~10 x 10, where OpenBLAS's threads only hand work off and spin, and with the
# worker processes of `figures` and `audit` (paper_repro.paper.pool) on every core they compete with them.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .. import __version__  # noqa: E402
from ..errors import PaperReproError  # noqa: E402
from . import _interrupt  # noqa: E402
from ._interrupt import EXIT_INTERRUPTED  # noqa: E402

#: The commands, in the order ``--help`` lists them: each is the module ``paper_repro.cli.<name>``.
COMMANDS = ("design", "simulate", "repair", "audit", "figures", "where")

DESCRIPTION = "The command line of paper-repro: design, simulate, repair, audit, figures, where."
EPILOG = ("exit codes: 0 success; 2 bad input; 3 a hypothesis of the paper's theorems fails for this input; "
          "4 a run did not complete or diverges (what was computed is still written); 130 stopped by Ctrl-C or "
          "SIGTERM; 1 unexpected error")


def build_parser() -> argparse.ArgumentParser:
    """The ``paper-repro`` parser: ``--version`` and one subcommand per entry of :data:`COMMANDS`
    (its module's ``add_parser``), each with ``--quiet`` and the exit codes in its epilog.

    Returns
    -------
    argparse.ArgumentParser
        A :class:`paper_repro.cli._common.Parser` (one-line errors, exit status 2); a command is required.
    """
    from ..progress import DELAY
    from ._common import Parser  # numpy: imported once the interrupt handlers are set (main)

    p = Parser(prog="paper-repro", description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("--version", action="version", version=f"paper-repro {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    for name in COMMANDS:
        cmd = importlib.import_module(f"{__name__}.{name}").add_parser(sub)
        cmd.epilog = "\n".join(filter(None, (cmd.epilog, EPILOG)))  # a command's own epilog, then the exit codes
        cmd.add_argument("--quiet", action="store_true", help="no progress bars (they show on a terminal's stderr "
                                                              f"only, for work longer than {DELAY:g} s)")
    return p


#: Exit status when the reader of stdout has gone (128 + SIGPIPE, what a shell reports for such a tool).
EXIT_BROKEN_PIPE = 141


def _silence_stdout() -> None:
    """Point stdout at os.devnull, so that the interpreter's last flush does not fail a second time."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # no file descriptor behind stdout: nothing is flushed to a pipe
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; its exit status. ``argv`` None: the program's own arguments (the console script,
    ``python -m paper_repro.cli``), and an interrupted command then ends the process at once
    (:func:`paper_repro.cli._interrupt.exit_now`: the interpreter's teardown with the solvers loaded
    takes ~0.6 s); with ``argv`` given (in-process callers), it returns 130.

    Parameters
    ----------
    argv : sequence of str or None, optional
        The arguments after the program name (default None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status of the module docstring: 0, 2, 3 or 4 from the command or its
        :class:`~paper_repro.errors.PaperReproError`, 1 unexpected, 130 interrupted, 141 stdout closed.

    Raises
    ------
    SystemExit
        From the parser: status 0 for ``--help`` / ``--version``, 2 for an invalid option or argument.
    """
    program = argv is None
    argv = sys.argv[1:] if argv is None else list(argv)
    prog = "paper-repro" + (f" {argv[0]}" if argv and argv[0] in COMMANDS else "")
    with _interrupt.handling(prog):  # before the heavy imports: Ctrl-C at import is handled too
        try:
            return _run(argv, prog)
        except KeyboardInterrupt as exc:  # SIGINT or SIGTERM (cli._interrupt): one line, exit 130
            _interrupt.stop_children()
            detail = getattr(exc, "detail", "")
            print(f"{prog}: interrupted ({_interrupt.last_signal()})" + (f"; {detail}" if detail else ""),
                  file=sys.stderr)
            if program:
                _interrupt.exit_now()
            return EXIT_INTERRUPTED


def _run(argv: list[str], prog: str) -> int:
    args = build_parser().parse_args(argv)
    try:
        from ..progress import set_quiet

        set_quiet(args.quiet)
        status = args.func(args)
        sys.stdout.flush()  # here, so that a closed pipe is seen below and not at the interpreter's exit
        return status
    except PaperReproError as exc:
        print(f"{prog}: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # the reader closed our output (e.g. `| head`): stop quietly, as shell tools do
        _silence_stdout()
        return EXIT_BROKEN_PIPE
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


__all__ = ["COMMANDS", "EXIT_BROKEN_PIPE", "EXIT_INTERRUPTED", "build_parser", "main"]
