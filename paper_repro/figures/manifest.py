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
    """MANIFEST.json entries (DESIGN.md fields file, paper_label, variant, command, sha256; plus caption,
    readings), sorted by file."""
    return [{"file": a.file, "paper_label": list(a.paper_label) if isinstance(a.paper_label, tuple) else a.paper_label,
             "variant": a.variant, "command": COMMAND,
             "sha256": _sha256(outdir / a.file), "caption": a.caption, "readings": list(a.readings)}
            for a in sorted(artifacts, key=lambda a: a.file)]


def readme_text(artifacts: Sequence[Artifact]) -> str:
    """figures/README.md: one section per artifact stem (its formats, label, variant, caption, readings)."""
    stems: dict[str, list[Artifact]] = {}
    for a in sorted(artifacts, key=lambda a: a.file):
        stems.setdefault(a.file.rsplit(".", 1)[0], []).append(a)
    out = ["# figures/", "", f"Everything here is written by `{COMMAND}` (paper_repro/figures.py); every number is "
           "computed when it runs. MANIFEST.json lists each file with its sha256. Variants: **published** = the "
           "paper's printed numbers under the stated readings, **rederived** = the package's own design.", ""]
    for stem, arts in stems.items():
        a = arts[0]
        out += [f"## {stem}", "", "Files: " + ", ".join(f"`{x.file}`" for x in arts) + f". Paper label: "
                f"`{a.paper_label}`. Variant: {a.variant or 'n/a'}.", "", a.caption, ""]
        if a.readings:
            out += ["Readings assumed:", ""] + [f"- {r}" for r in a.readings] + [""]
    return "\n".join(out)
