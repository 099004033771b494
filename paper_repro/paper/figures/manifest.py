"""figures/MANIFEST.json (file, paper_label, variant, command, sha256, caption, readings) and figures/README.md."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from .style import COMMAND, Artifact

__all__ = ["manifest_entries", "readme_text"]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def manifest_entries(artifacts: Sequence[Artifact], *, outdir: Path) -> list[dict]:
    """MANIFEST.json entries, sorted by file: the contract's fields file, paper_label, variant, command,
    sha256 (of the file as written in ``outdir``), plus caption and readings.

    Parameters
    ----------
    artifacts : sequence of Artifact
        The files written.
    outdir : Path
        Where the files are.

    Returns
    -------
    list of dict
        One per artifact, sorted by file; a tuple paper_label becomes a list.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp())
    >>> _ = (out / "a.txt").write_text("a")
    >>> e, = manifest_entries([Artifact(file="a.txt", paper_label=None, variant=None, caption="A.")], outdir=out)
    >>> e["command"], e["sha256"][:12]
    ('make figures', 'ca978112ca1b')
    """
    return [{"file": a.file, "paper_label": list(a.paper_label) if isinstance(a.paper_label, tuple) else a.paper_label,
             "variant": a.variant, "command": COMMAND,
             "sha256": _sha256(outdir / a.file), "caption": a.caption, "readings": list(a.readings)}
            for a in sorted(artifacts, key=lambda a: a.file)]


def readme_text(artifacts: Sequence[Artifact]) -> str:
    """figures/README.md: one section per artifact stem (its formats, label, variant, caption, readings).

    Parameters
    ----------
    artifacts : sequence of Artifact
        The files written; those sharing a stem (``f.png``, ``f.pdf``) get one section, from the first by name.

    Returns
    -------
    str
        The Markdown text.

    Examples
    --------
    >>> arts = [Artifact(file=f"f.{e}", paper_label="fig:Fig3", variant="published", caption="States.") for e in ("png", "pdf")]
    >>> print(readme_text(arts).split("## ")[1])
    f
    <BLANKLINE>
    Files: `f.pdf`, `f.png`. Paper label: `fig:Fig3`. Variant: published.
    <BLANKLINE>
    States.
    <BLANKLINE>
    """
    stems: dict[str, list[Artifact]] = {}
    for a in sorted(artifacts, key=lambda a: a.file):
        stems.setdefault(a.file.rsplit(".", 1)[0], []).append(a)
    out = ["# figures/", "", f"Everything here is written by `{COMMAND}` (paper_repro/paper/figures/); every number is "
           "computed when it runs. MANIFEST.json lists each file with its sha256. Variants: **published** = the "
           "paper's printed numbers under the stated readings, **rederived** = the package's own design.", ""]
    for stem, arts in stems.items():
        a = arts[0]
        out += [f"## {stem}", "", "Files: " + ", ".join(f"`{x.file}`" for x in arts) + f". Paper label: "
                f"`{a.paper_label}`. Variant: {a.variant or 'n/a'}.", "", a.caption, ""]
        if a.readings:
            out += ["Readings assumed:", ""] + [f"- {r}" for r in a.readings] + [""]
    return "\n".join(out)
