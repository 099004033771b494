"""``paper-repro audit``: check the paper's claims and published numbers (:mod:`paper_repro.audit`)."""

from __future__ import annotations

import argparse

from ._common import output

HELP = "check the paper's claims and published numbers"


def add_parser(subparsers) -> argparse.ArgumentParser:
    a = subparsers.add_parser("audit", help=HELP)
    a.add_argument("--only", nargs="+", metavar="ID", help="check only these claim ids")
    a.add_argument("--json", metavar="OUT", help="write the audit report (JSON, schema paper-repro/audit/1) to OUT")
    a.add_argument("--markdown", metavar="OUT", help="write the audit report (Markdown) to OUT")
    a.set_defaults(func=run)
    return a


def run(args: argparse.Namespace) -> int:
    output(args.json, option="--json")
    output(args.markdown, option="--markdown")
    from .. import audit

    report = audit.run_audit(only=tuple(args.only) if args.only else None)
    print(audit.render_table(report))
    if args.json:
        audit.write_json(report, args.json)
    if args.markdown:
        audit.write_markdown(report, args.markdown)
    return 0
