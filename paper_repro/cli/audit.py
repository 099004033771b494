"""``paper-repro audit``: check the paper's claims and published numbers (:mod:`paper_repro.paper.audit`).

Its options are checked before the audit is imported (its claims load the numerics): the ids of
``--only`` against :func:`paper_repro.paper.claim_ids.scan` (read from the claim modules' source, not
imported), the output paths, ``--readme`` with ``--only``."""

from __future__ import annotations

import argparse
import difflib

from .. import input_files
from ..errors import ModelError
from ..outputs import atomic_path
from ._common import output

HELP = "check the paper's claims and published numbers"


def add_parser(subparsers) -> argparse.ArgumentParser:
    a = subparsers.add_parser("audit", help=HELP)
    a.add_argument("--only", nargs="+", metavar="ID", help="check only these claim ids and print each in full "
                   "(statement, method, verdict, severity, root cause, evidence)")
    a.add_argument("--list", action="store_true", help="print the claim ids and exit")
    a.add_argument("--json", metavar="OUT", help="write the audit report (JSON, schema paper-repro/audit/1) to OUT")
    a.add_argument("--markdown", metavar="OUT", help="write the audit report (Markdown) to OUT")
    a.add_argument("--readme", metavar="README", help="rewrite the generated findings list of README (a full run only)")
    a.set_defaults(func=run)
    return a


def checked_ids(ids: list[str]) -> tuple[str, ...]:
    """``ids`` if each is a claim id, else ModelError naming the unknown ones (with the nearest ids)."""
    from ..paper.claim_ids import scan  # the application's, light: no numerics

    known = scan()
    unknown = [i for i in dict.fromkeys(ids) if i not in known]
    if not unknown:
        return tuple(ids)
    near = sorted({m for i in unknown for m in difflib.get_close_matches(i, known, n=3)})
    hint = f"; nearest: {', '.join(near)}" if near else ""
    raise ModelError(f"unknown claim id(s) {', '.join(unknown)}{hint}; `paper-repro audit --list` prints the "
                     f"{len(known)} ids")


def run(args: argparse.Namespace) -> int:
    if args.list:
        from ..paper.claim_ids import scan

        print("\n".join(scan()))
        return 0
    only = checked_ids(args.only) if args.only else None
    if args.readme and only:
        raise ModelError("--readme needs the full audit: drop --only")
    output(args.json, option="--json")
    output(args.markdown, option="--markdown", inputs=[args.json])
    if args.readme:
        input_files.read_text_file(args.readme, what="--readme file")  # it must exist: its list is rewritten
        output(args.readme, option="--readme", inputs=[args.json, args.markdown])
    from ..paper import audit

    report = audit.run_audit(only=only)
    # the files first (each atomically): a closed stdout does not cancel them
    for path, option, write in ((args.json, "--json", audit.write_json), (args.markdown, "--markdown",
                                                                          audit.write_markdown)):
        if path:
            with atomic_path(path, name=option) as tmp:
                write(report, tmp)
    if args.readme:
        with atomic_path(args.readme, name="--readme", copy=True) as tmp:  # its findings list, rewritten in place
            audit.update_readme(report, tmp)
    if only:
        print("\n\n".join(audit.render_claim(c) for c in report.claims))
    else:
        print(audit.render_table(report))
    return 0
