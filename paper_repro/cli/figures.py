"""``paper-repro figures``: regenerate every figure and table (:mod:`paper_repro.paper.figures`)."""

from __future__ import annotations

import argparse
import contextlib

from .. import input_files
from ..errors import ModelError
from ..outputs import atomic_path, staging_folder
from ._common import output

HELP = "regenerate every figure and table"


def add_parser(subparsers) -> argparse.ArgumentParser:
    f = subparsers.add_parser("figures", help=HELP)
    f.add_argument("--outdir", default="figures", metavar="DIR", help="folder for the figures, tables and MANIFEST.json "
                   "(default: figures)")
    f.add_argument("--audit-markdown", metavar="OUT", help="also write the audit report (Markdown), e.g. AUDIT.md")
    f.add_argument("--readme", metavar="README", help="also rewrite the generated findings list of README from the "
                   "same audit, e.g. README.md")
    f.set_defaults(func=run)
    return f


def run(args: argparse.Namespace) -> int:
    output(args.audit_markdown, option="--audit-markdown")
    if args.readme:
        input_files.read_text_file(args.readme, what="--readme file")  # it must exist: its list is rewritten
        output(args.readme, option="--readme", inputs=[args.audit_markdown])
    outdir = input_files.output_folder(args.outdir, name="--outdir")
    try:  # created now (make_all would), so that a folder that cannot be made fails before the work
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelError(f"--outdir {outdir}: cannot create it: {exc.strerror or exc}") from None
    import matplotlib

    matplotlib.use("Agg")  # files only; the library never selects a backend
    from ..paper import figures

    with contextlib.ExitStack() as stack:  # every file atomically: a failed or stopped run changes none
        markdown = stack.enter_context(atomic_path(args.audit_markdown, name="--audit-markdown")) \
            if args.audit_markdown else None
        readme = stack.enter_context(atomic_path(args.readme, name="--readme", copy=True)) if args.readme else None
        staged = stack.enter_context(staging_folder(outdir, name="--outdir"))
        manifest = figures.make_all(outdir=staged, audit_markdown=markdown, readme=readme)
    print(f"wrote {len(manifest)} artifacts to {args.outdir} (see {args.outdir}/MANIFEST.json)")
    return 0
