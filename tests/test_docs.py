"""The documentation names only what the repository holds, and says what the code does.

- README.md: every file path and command it names exists (paths in the repository, `make`
  targets, `paper-repro` commands with their options, `python -m` modules);
- docs/contracts.md: every command and option of the CLI, every exit code, every key of a design
  file, every module and package of paper_repro/ (the layout);
- docs/labels.md: every \\label of the source, with its line and environment;
- the docstrings: every public function (named in its module's ``__all__``) has the numpydoc
  sections its signature needs (Parameters, Returns or Yields).
Each scanner is also run on a made-up text it must reject, so the checks can fail.
"""

from __future__ import annotations

import argparse
import fnmatch
import importlib
import importlib.util
import inspect
import pkgutil
import types
import re
import shlex
from pathlib import Path

import pytest

import paper_repro
from paper_repro.paper import source
from paper_repro.cli import COMMANDS, EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, build_parser
from paper_repro.design import design
from paper_repro.model import SwitchedLinearSystem

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")
CONTRACTS = (ROOT / "docs" / "contracts.md").read_text(encoding="utf-8")
LABELS = (ROOT / "docs" / "labels.md").read_text(encoding="utf-8")
EXTENSIONS = (".md", ".json", ".py", ".toml", ".lock", ".csv", ".txt", ".tex", ".png", ".pdf")
TOP_LEVEL = {p.name for p in ROOT.iterdir()}


def _subcommand_options() -> dict[str, set[str]]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: {o for a in p._actions for o in a.option_strings} for name, p in sub.choices.items()}


OPTIONS = _subcommand_options()
MAKE_TARGETS = set(re.findall(r"^([a-z]+):", (ROOT / "Makefile").read_text(), flags=re.M))


def named_paths(text: str) -> set[str]:
    """Backticked tokens and link targets that name a file or directory of the repository: a path
    with a known extension, a trailing slash, or a first segment that is a top-level entry."""
    tokens = set(re.findall(r"`([^`\s]+)`", text)) | set(re.findall(r"\]\(([^)\s#]+)\)", text))
    out = set()
    for t in tokens:
        if t.startswith("http") or not re.fullmatch(r"[\w.\-]+(/[\w.\-*]+)*/?", t):
            continue
        if t.endswith(EXTENSIONS) or t.endswith("/") or ("/" in t and t.split("/")[0] in TOP_LEVEL):
            out.add(t)
    return out


def _repository_paths() -> set[str]:
    """Every file and directory of the repository (relative, posix; directories with a slash)."""
    out = set()
    for p in ROOT.rglob("*"):
        rel = p.relative_to(ROOT)
        if rel.parts[0] in (".git", ".venv", "build") or "__pycache__" in rel.parts or rel.parts[0].endswith(".egg-info"):
            continue
        out.add(rel.as_posix() + ("/" if p.is_dir() else ""))
    return out


REPOSITORY = _repository_paths()


def missing_paths(text: str, base: Path) -> list[str]:
    """Named paths that are not in the repository: relative to the root, to ``base``, or (a module
    named by its short path, as the README's layout does) the end of a path in the repository."""
    prefix = base.relative_to(ROOT).as_posix() + "/" if base != ROOT else ""
    out = []
    for t in sorted(named_paths(text)):
        if t.startswith("."):
            continue  # an extension (`.csv`) or a file made by make (`.venv`)
        if not any(fnmatch.fnmatch(p, pat) for p in REPOSITORY for pat in (t, prefix + t, "*/" + t)):
            out.append(t)
    return out


def command_errors(text: str) -> list[str]:
    """Commands in backticks: `make X`, `paper-repro CMD --opt ...`, `python -m MOD ...`."""
    out = []
    for cmd in re.findall(r"`((?:make|paper-repro|python -m|\.venv/bin/python -m) [^`]*)`", text):
        words = [w.strip("[]()") for w in shlex.split(cmd.replace("|", " "))]
        if words[0] == "make":
            out += [f"{cmd}: no make target {w}" for w in words[1:] if w not in MAKE_TARGETS and "=" not in w]
        elif words[0] == "paper-repro":
            if words[1].startswith("--"):
                continue
            if words[1] not in OPTIONS:
                out.append(f"{cmd}: no command {words[1]}")
                continue
            out += [f"{cmd}: {words[1]} has no option {w}" for w in words[2:]
                    if w.startswith("--") and w.split("=")[0] not in OPTIONS[words[1]]]
        else:
            module = words[words.index("-m") + 1]
            if importlib.util.find_spec(module) is None:
                out.append(f"{cmd}: no module {module}")
    return out


def test_readme_names_only_what_exists():
    assert not missing_paths(README, ROOT)
    assert not command_errors(README)
    assert "docs/contracts.md" in named_paths(README)


def test_the_readme_scanners_reject_what_does_not_exist():
    fake = "Run `make figurez`, `paper-repro audit --onli X`, `paper-repro wher x`, `python -m paper_repro.nope`; " \
           "see `docs/nothing.md`, [x](paper_repro/none.py) and `paper_repro/gone/`."
    assert len(command_errors(fake)) == 4
    assert missing_paths(fake, ROOT) == ["docs/nothing.md", "paper_repro/gone/", "paper_repro/none.py"]
    assert not missing_paths("`||x||_d`, `1/rho_min`, `V_j/V_i`, `.venv`", ROOT)


def test_docs_name_only_what_exists():
    for doc in (CONTRACTS, LABELS):
        assert not missing_paths(doc, ROOT / "docs")
        assert not command_errors(doc)


def test_contracts_list_every_command_and_option():
    for name in COMMANDS:
        assert f"`paper-repro {name}" in CONTRACTS, name
        for option in OPTIONS[name] - {"-h", "--help"}:
            assert re.search(rf"{re.escape(option)}\b", CONTRACTS), f"{name} {option}"


def test_contracts_list_every_exit_code():
    table = dict(re.findall(r"^\| (\d+) \| (.+) \|$", CONTRACTS, flags=re.M))
    assert sorted(table, key=int) == ["0", "1", "2", "3", "4", str(EXIT_INTERRUPTED), str(EXIT_BROKEN_PIPE)]


def test_contracts_layout_lists_every_module():
    layout = CONTRACTS.split("```")[1]
    names = {p.name for p in (ROOT / "paper_repro").iterdir() if not p.name.startswith("_")
             and (p.suffix == ".py" or (p.is_dir() and p.name != "__pycache__"))}
    missing = [n for n in sorted(names) if not re.search(rf"^\s+{re.escape(n)}/?\s", layout, flags=re.M)]
    assert not missing, f"docs/contracts.md's layout does not list {missing}"


@pytest.fixture(scope="module")
def design_json():
    system = SwitchedLinearSystem.from_toml(ROOT / "examples" / "chain3.toml")
    return design(system, mu=-0.2, rho=1.0, certify=False).to_json()


def test_contracts_show_every_key_of_the_design_file(design_json):
    block = CONTRACTS.split("## Design file")[1].split("```")[1]
    assert not [k for k in design_json if f'"{k}"' not in block]
    assert not [k for k in design_json["modes"][0] if f'"{k}"' not in block]
    assert not [k for k in design_json["checks"] if re.sub(r"mode\d+", "modeK", k) not in CONTRACTS]


def test_labels_table_has_every_label_with_its_line():
    rows = {m[0]: (m[1], int(m[2])) for m in re.findall(r"^\| `([^`]+)` \| ([^|]+?) \| (\d+) \|", LABELS, flags=re.M)}
    assert sorted(rows) == sorted(source.labels())
    for label, (env, line) in rows.items():
        s = source.where(label)
        expected = s.environment if s.number is None else f"{s.environment.capitalize()} {s.number}"
        assert (env, line) == (expected, s.line), label


def _numpydoc_gaps(module) -> list[str]:
    """The public functions of ``module`` (named in ``__all__``, defined there) without the numpydoc
    sections their signature needs: Parameters when they take any, Returns (or Yields) unless they
    are annotated to return None. Cached functions count (unwrapped); numba's compiled kernels
    (paper_repro.kernels, ``py_func``) do not: they write into arrays their callers allocate, and
    their docstrings state that layout in prose."""
    out = []
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name)
        fn = inspect.unwrap(obj)
        if hasattr(obj, "py_func") or not inspect.isfunction(fn) or fn.__module__ != module.__name__:
            continue
        doc, sig = inspect.getdoc(fn) or "", inspect.signature(fn)
        if any(p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in sig.parameters.values()) and \
                not re.search(r"^Parameters\n-{3,}$", doc, re.M):
            out.append(f"{module.__name__}.{name}: no Parameters section")
        if sig.return_annotation not in (None, "None") and not re.search(r"^(Returns|Yields)\n-{3,}$", doc, re.M):
            out.append(f"{module.__name__}.{name}: no Returns section")
    return out


def test_every_public_function_has_its_numpydoc_sections():
    names = [m.name for m in pkgutil.walk_packages(paper_repro.__path__, "paper_repro.")
             if not m.name.startswith("paper_repro.proofs") and not m.name.endswith("__main__")]
    gaps = [g for name in names for g in _numpydoc_gaps(importlib.import_module(name))]
    assert not gaps, gaps


def test_the_numpydoc_scanner_rejects_a_bare_docstring():
    module = types.ModuleType("made_up")

    def f(x: int) -> int:
        """Twice x."""
        return 2 * x

    f.__module__, module.f, module.__all__ = "made_up", f, ["f"]
    assert _numpydoc_gaps(module) == ["made_up.f: no Parameters section", "made_up.f: no Returns section"]
