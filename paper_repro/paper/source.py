"""The paper's LaTeX source, shipped inside the package, and the statements its labels name.

Docstrings, messages and audit claims cite the source's ``\\label``s (``eq:u``, ``eq:MLF_LMI``,
``theorem:free_disturbances``): :func:`where` returns the statement a label names (the innermost
environment holding the ``\\label``: an equation, a theorem, a figure, ...) with its lines, and
``paper-repro where LABEL`` prints it. The source is package data (``paper_repro/paper/data/``), so a
non-editable install has it too; docs/labels.md says each label's statement in words.
"""

from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass
from importlib import resources

from paper_repro.errors import ModelError

__all__ = ["SOURCE_NAME", "Statement", "labels", "read_source", "source_path", "where"]

SOURCE_NAME = "000_6dec2cb9ccd27045.txt"
"""File name of the paper's LaTeX source (in ``paper_repro/paper/data/``)."""

#: Environments that structure a statement without being one: a label inside them belongs to the
#: enclosing environment.
_TRANSPARENT = frozenset({"itemize", "enumerate", "aligned", "cases", "bmatrix", "array", "gather*"})
#: Environments LaTeX numbers with their own counter (\newtheorem in the preamble, figures).
_COUNTED = ("theorem", "lemma", "corollary", "remark", "definition", "figure")
_LABEL = re.compile(r"\\label\{([^}]*)\}")
_ENV = re.compile(r"\\(begin|end)\{([^}]*)\}")


@dataclass(frozen=True)
class Statement:
    """The statement a label names: the ``environment`` holding it, its source ``text`` (lines
    ``first_line`` to ``last_line``, 1-based, of :data:`SOURCE_NAME`), the ``line`` of the label, and
    ``number``, the printed number of a theorem-like environment or figure (None for equations)."""

    label: str
    environment: str
    number: int | None
    line: int
    first_line: int
    last_line: int
    text: str

    def render(self) -> str:
        """The statement as ``paper-repro where`` prints it: a heading line, then the source text."""
        kind = self.environment if self.number is None else f"{self.environment.capitalize()} {self.number}"
        return (f"{self.label}: {kind}, lines {self.first_line}-{self.last_line} of paper_repro/paper/data/{SOURCE_NAME} "
                f"(label on line {self.line})\n{self.text}")


def source_path():
    """The packaged source as an importlib.resources Traversable (a path on a normal install).

    Returns
    -------
    importlib.resources.abc.Traversable
        ``paper_repro/paper/data/`` + :data:`SOURCE_NAME` (not checked to exist).

    Examples
    --------
    >>> source_path().name
    '000_6dec2cb9ccd27045.txt'
    """
    return resources.files("paper_repro.paper").joinpath("data", SOURCE_NAME)


@functools.cache
def read_source() -> str:
    """The paper's LaTeX source as text.

    Returns
    -------
    str
        The file's contents (UTF-8).

    Examples
    --------
    >>> read_source().startswith("\\\\documentclass")
    True
    """
    return source_path().read_text(encoding="utf-8")


@functools.cache
def _index() -> dict[str, Statement]:
    text = read_source()
    starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def line_of(pos: int) -> int:
        lo, hi = 0, len(starts)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if starts[mid] <= pos else (lo, mid)
        return lo + 1

    out: dict[str, Statement] = {}
    stack: list[tuple[str, int, int | None]] = []  # (environment, start, number)
    counters = dict.fromkeys(_COUNTED, 0)
    events = sorted([(m.start(), "env", m) for m in _ENV.finditer(text)] +
                    [(m.start(), "label", m) for m in _LABEL.finditer(text)], key=lambda e: e[0])
    for pos, kind, m in events:
        if kind == "env" and m.group(1) == "begin":
            env = m.group(2)
            if env in counters:
                counters[env] += 1
            stack.append((env, pos, counters.get(env)))
        elif kind == "env":
            while stack and stack[-1][0] != m.group(2):
                stack.pop()
            if stack:
                stack.pop()
        else:
            env, start, number = next((s for s in reversed(stack) if s[0] not in _TRANSPARENT), ("text", pos, None))
            end = text.find(f"\\end{{{env}}}", pos)
            end = len(text) if env == "text" or end < 0 else end + len(f"\\end{{{env}}}")
            out[m.group(1)] = Statement(label=m.group(1), environment=env, number=number, line=line_of(pos),
                                        first_line=line_of(start), last_line=line_of(end - 1),
                                        text=text[starts[line_of(start) - 1]:end])
    return out


def labels() -> tuple[str, ...]:
    """Every ``\\label`` of the source, in the order they appear.

    Returns
    -------
    tuple of str
        The label names, by the line of their ``\\label`` (one entry per name: a repeated label counts once,
        at its last occurrence).

    Examples
    --------
    >>> labels()[:2]
    ('eq:switched_linear', 'eq:SN')
    """
    return tuple(sorted(_index(), key=lambda k: _index()[k].line))


def where(label: str) -> Statement:
    """The statement the paper's ``\\label{label}`` names.

    Parameters
    ----------
    label : str
        A label of the source, e.g. ``"eq:u"`` or ``"theorem:free_disturbances"``.

    Returns
    -------
    Statement
        The innermost environment holding the label (lists and inner alignments are skipped),
        with its lines and, for theorem-like environments and figures, the printed number.

    Raises
    ------
    ModelError
        The source has no such label (the message suggests the nearest ones).

    Examples
    --------
    >>> s = where("eq:Gh_def")
    >>> (s.environment, s.first_line, s.line, s.last_line)
    ('equation', 401, 403, 404)
    >>> print(s.text.splitlines()[1].strip())
    \\Gh_\\ds = I_n + \\mu \\Gh_0
    >>> where("theorem:free_disturbances").number
    6
    """
    index = _index()
    if label not in index:
        near = difflib.get_close_matches(str(label), list(index), n=3)
        hint = f"; nearest: {', '.join(near)}" if near else ""
        raise ModelError(f"the paper has no \\label{{{label}}}{hint} (paper-repro where --list lists them)")
    return index[label]
