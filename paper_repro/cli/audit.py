"""``paper-repro audit``: check the paper's claims and published numbers (:mod:`paper_repro.audit`)."""

from __future__ import annotations

import argparse

from ._common import output

HELP = "check the paper's claims and published numbers"


def add_parser(subparsers) -> argparse.ArgumentParser:
    a = subparsers.add_parser("audit", help=HELP)
    a.add_argument("--only", nargs="+", metavar="ID", help="check only these claim ids and print each in full "
                   "(statement, method, verdict, severity, root cause, evidence)")
    a.add_argument("--json", metavar="OUT", help="write the audit report (JSON, schema paper-repro/audit/1) to OUT")
    a.add_argument("--markdown", metavar="OUT", help="write the audit report (Markdown) to OUT")
    a.add_argument("--readme", metavar="README", help="rewrite the generated findings list of README (a full run only)")
    a.set_defaults(func=run)
    return a


def run(args: argparse.Namespace) -> int:
    output(args.json, option="--json")
    output(args.markdown, option="--markdown")
    from .. import audit
    from ..errors import ModelError

    if args.readme and args.only:
        raise ModelError("--readme needs the full audit: drop --only")
    report = audit.run_audit(only=tuple(args.only) if args.only else None)
    if args.only:
        print("\n\n".join(audit.render_claim(c) for c in report.claims))
    else:
        print(audit.render_table(report))
    if args.json:
        audit.write_json(report, args.json)
    if args.markdown:
        audit.write_markdown(report, args.markdown)
    if args.readme:
        audit.update_readme(report, args.readme)
    return 0
