"""The import graph of the package, read from the source (AST: every import statement, those inside
functions too), its layers, and docs/architecture.md drawn from it.

``python tests/import_graph.py`` rewrites docs/architecture.md; tests/test_architecture.py checks that
the committed file is what this renders, so the drawing cannot drift from the code.

Layers: the **library** is every module of paper_repro/ outside the two below; the **application** is
paper_repro.paper (the paper's data, scenarios, corrected examples, pool, audit, figures) and
paper_repro.proofs (the top-level proofs/); the **CLI** is paper_repro.cli.
"""

from __future__ import annotations

import ast
import functools
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ARCHITECTURE = ROOT / "docs" / "architecture.md"
#: Folder -> the package it is (proofs/ ships as paper_repro.proofs: pyproject.toml's package-dir).
FOLDERS = {ROOT / "paper_repro": "paper_repro", ROOT / "proofs": "paper_repro.proofs"}
LAYERS = ("library", "application", "CLI")


def layer(module: str) -> str:
    """The layer of a module of the package (module docstring)."""
    sub = module.split(".")[1] if "." in module else ""
    return "CLI" if sub == "cli" else "application" if sub in ("paper", "proofs") else "library"


def _files() -> dict[str, Path]:
    """module name -> its file, for every module of the package."""
    out = {}
    for folder, package in FOLDERS.items():
        for path in sorted(folder.rglob("*.py")):
            if "__pycache__" in path.parts or (package == "paper_repro" and path.relative_to(folder).parts[0] == "proofs"):
                continue
            parts = [package] + list(path.relative_to(folder).with_suffix("").parts)
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


@dataclass(frozen=True, order=True)
class Edge:
    """``source`` imports ``target``; ``lazy``: only inside a function (or class) body."""

    source: str
    target: str
    lazy: bool


def _targets(node: ast.AST, module: str, is_package: bool, modules: set[str]) -> list[str]:
    """The package modules an import statement of ``module`` names."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in modules]
    package = module if is_package else module.rsplit(".", 1)[0]
    if node.level:
        base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1] + ([node.module] if node.module else []))
    else:
        base = node.module or ""
    found = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules]
    if len(found) < len(node.names) and base in modules:
        found.append(base)  # names defined in the module (or package) itself
    return found


@functools.cache
def edges() -> tuple[Edge, ...]:
    """Every import edge between the package's modules, sorted; lazy only where every import of the
    target from that module is inside a function or class body (read once per process)."""
    files = _files()
    modules = set(files)
    found: dict[tuple[str, str], bool] = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        nested = {id(inner) for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                                               ast.ClassDef))
                  for inner in ast.walk(node) if isinstance(inner, (ast.Import, ast.ImportFrom))}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _targets(node, module, path.name == "__init__.py", modules):
                    if target != module:
                        key = (module, target)
                        found[key] = found.get(key, True) and id(node) in nested
    return tuple(sorted(Edge(s, t, lazy) for (s, t), lazy in found.items()))


def modules() -> list[str]:
    return sorted(_files())


def pipeline_order(names: list[str], graph) -> list[str]:
    """``names`` in an order where every module comes after those it imports (Kahn's algorithm, the
    alphabetically first ready module next); ValueError on a cycle."""
    deps = {n: {e.target for e in graph if e.source == n and e.target in names} for n in names}
    out: list[str] = []
    while deps:
        ready = sorted(n for n, d in deps.items() if not d - set(out))
        if not ready:
            raise ValueError(f"import cycle among {sorted(deps)}")
        out.append(ready[0])
        del deps[ready[0]]
    return out


def _short(module: str) -> str:
    return module.removeprefix("paper_repro.") if module != "paper_repro" else "paper_repro (__init__)"


def _row(module: str, graph, targets_in: tuple[str, ...]) -> str:
    cells = []
    for name in targets_in:
        shown = [_short(e.target) + (" (lazy)" if e.lazy else "") for e in graph
                 if e.source == module and layer(e.target) == name]
        cells.append(", ".join(shown) or "-")
    return f"| `{_short(module)}` | " + " | ".join(cells) + " |"


def render() -> str:
    """docs/architecture.md."""
    graph, names = edges(), modules()
    by_layer = {name: [m for m in names if layer(m) == name] for name in LAYERS}
    counts = {(a, b): sum(layer(e.source) == a and layer(e.target) == b for e in graph) for a in LAYERS for b in LAYERS}
    lazy = {(a, b): sum(layer(e.source) == a and layer(e.target) == b and e.lazy for e in graph)
            for a in LAYERS for b in LAYERS}
    out = ["# Architecture: the layers and their imports", "",
           "Generated from the source by `python tests/import_graph.py` (every import statement of `paper_repro/`",
           "and `proofs/`, those inside functions too); `tests/test_architecture.py` checks that this file is what",
           "the code gives, that no library module imports the application, and that importing the library's",
           "design, simulation and repair loads no application module.", "",
           "Three layers. The **library** (`paper_repro/`, flat) is the generic theory and numerics: any switched",
           "linear system, any design. The **application** (`paper_repro/paper/`, and the sympy proofs `proofs/`,",
           "shipped as `paper_repro.proofs`) is this paper: its printed data and source, our scenarios, the",
           "corrected examples, the worker pool, the audit and the figures. The **CLI** (`paper_repro/cli/`) is the",
           "top entry, the only code that imports both (the application lazily, inside the commands that need it).",
           "", "```mermaid", "flowchart TD"]
    for name in LAYERS:
        out.append(f'  {name.lower()}["{name}: {len(by_layer[name])} modules"]')
    for a in LAYERS:
        for b in LAYERS:
            if a != b and counts[a, b]:
                note = f"{counts[a, b]} imports" + (f", {lazy[a, b]} lazy" if lazy[a, b] else "")
                out.append(f"  {a.lower()} -->|{note}| {b.lower()}")
    out += ["```", "",
            "Edges between the layers: " + "; ".join(f"{a} -> {b}: {counts[a, b]}" for a in LAYERS for b in LAYERS
                                                       if a != b) + ".", ""]
    out += ["## Library, in pipeline order", "",
            "Each module after those it imports (a topological order of the graph).", "",
            "| module | imports (library) |", "|---|---|"]
    out += [_row(m, graph, ("library",)) for m in pipeline_order(by_layer["library"], graph)]
    out += ["", "## Application", "", "| module | imports (library) | imports (application) |", "|---|---|---|"]
    out += [_row(m, graph, ("library", "application")) for m in by_layer["application"]]
    out += ["", "## CLI", "", "| module | imports (library) | imports (application) | imports (CLI) |",
            "|---|---|---|---|"]
    out += [_row(m, graph, LAYERS) for m in by_layer["CLI"]]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    ARCHITECTURE.write_text(render(), encoding="utf-8")
    print(f"wrote {ARCHITECTURE.relative_to(ROOT)}", file=sys.stderr)
