"""The layers (docs/architecture.md, tests/import_graph.py): the library imports nothing of the
application or the CLI, not even inside a function; importing the library's design, simulation and
repair in a fresh process loads no application module; drawing a figure from given data loads
neither cvxpy nor the paper's scenarios; docs/architecture.md is what the imports give, and the
layout of docs/contracts.md lists the library in an order where nothing imports a later stage."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap

import pytest

import import_graph
from import_graph import ARCHITECTURE, ROOT, Edge, edges, layer, modules, render


def test_no_library_module_imports_the_application_or_the_cli():
    wrong = [e for e in edges() if layer(e.source) == "library" and layer(e.target) != "library"]
    assert not wrong, f"the library imports a later layer: {wrong}"
    upward = [e for e in edges() if layer(e.source) == "application" and layer(e.target) == "CLI"]
    assert not upward, f"the application imports the CLI: {upward}"


def test_the_graph_reads_imports_inside_functions_and_relative_imports():
    graph = set(edges())
    assert Edge("paper_repro.cli.audit", "paper_repro.paper.audit", True) in graph  # inside run()
    assert Edge("paper_repro.design", "paper_repro.dwell_requirements", False) in graph  # from . import x
    assert Edge("paper_repro.paper.audit.registry", "paper_repro.errors", False) in graph  # absolute
    assert Edge("paper_repro.proofs.lemma_nilpotent", "paper_repro.proofs._common", False) in graph  # proofs/
    assert {layer(m) for m in modules()} == {"library", "application", "CLI"}
    assert layer("paper_repro.paper.figures.style") == "application" and layer("paper_repro.proofs") == "application"
    assert layer("paper_repro.hnorm") == layer("paper_repro") == "library" and layer("paper_repro.cli.where") == "CLI"


def test_architecture_md_is_what_the_imports_give():
    assert ARCHITECTURE.read_text(encoding="utf-8") == render(), \
        "docs/architecture.md is stale: run `python tests/import_graph.py`"
    assert "library -> application: 0" in render()


def test_importing_the_library_loads_no_application_module():
    library = [m for m in modules() if layer(m) == "library"]
    code = textwrap.dedent(f"""
        import importlib, sys
        import paper_repro.design, paper_repro.simulate, paper_repro.repair
        first = sorted(m for m in sys.modules if m.startswith(("paper_repro.paper", "paper_repro.proofs", "paper_repro.cli")))
        from paper_repro.model import SwitchedLinearSystem, require_controllable
        require_controllable(SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]])]))
        print("control.statesp" in sys.modules)  # python-control's code ran (lazy: paper_repro.lazy)
        for m in {library!r}:
            importlib.import_module(m)
        print(first, sorted(m for m in sys.modules if m.startswith(("paper_repro.paper", "paper_repro.proofs",
                                                                     "paper_repro.cli"))))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    # the design's and the repair's controllability gate is exact (model.require_controllable): no
    # python-control import (~1.5 s of every command's start-up)
    assert out.stdout.split() == ["False", "[]", "[]"], out.stdout


def test_drawing_a_figure_from_given_data_imports_no_cvxpy(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        from pathlib import Path
        import matplotlib
        matplotlib.use("Agg")
        import numpy as np
        from types import SimpleNamespace
        from paper_repro.signals import Schedule
        from paper_repro.paper.figures import plots, style

        schedule = Schedule.from_segments([0.0, 0.5, 1.0], [0, 1, 0], t_final=2.0)
        t = np.linspace(0.0, 2.0, 21)
        run = SimpleNamespace(t=t, x=np.exp(-t)[:, None] * [1.0, 2.0], u=-np.exp(-t)[:, None])
        with matplotlib.rc_context(style.STYLE):
            a = plots.states_inputs_figure(schedule=schedule, columns=[plots.Column(title="given", result=run)])
            b = plots.log_curves_figure(schedule=schedule, curves=[plots.Curve(label="V", t=t, y=np.exp(-t))],
                                        ylabel="V", title="given")
            files = style.save(a, outdir=Path({str(tmp_path)!r}), stem="a", caption="", paper_label=None, variant=None)
            files += style.save(b, outdir=Path({str(tmp_path)!r}), stem="b", caption="", paper_label=None, variant=None)
        print(len(files), sorted(m for m in ("cvxpy", "sympy", "scipy", "paper_repro.paper.scenarios",
                                             "paper_repro.paper.audit", "paper_repro.design") if m in sys.modules))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["4", "[]"], out.stdout
    assert all((tmp_path / f).stat().st_size > 0 for f in ("a.png", "a.pdf", "b.png", "b.pdf"))


def test_contracts_layout_lists_the_library_in_pipeline_order():
    """Each library module of docs/contracts.md's layout comes after every library module it imports."""
    layout = (ROOT / "docs" / "contracts.md").read_text(encoding="utf-8").split("```")[1]
    listed = re.findall(r"^  (\w+)\.py\s", layout, flags=re.M)
    library = {m.removeprefix("paper_repro.") for m in modules() if layer(m) == "library" and m != "paper_repro"}
    assert set(listed) >= library, f"the layout does not list {sorted(library - set(listed))}"
    position = {name: i for i, name in enumerate(listed)}
    late = [f"{e.source} imports {e.target}" for e in edges() if layer(e.source) == layer(e.target) == "library"
            and e.target != "paper_repro" and e.source != "paper_repro"
            and position[e.target.removeprefix("paper_repro.")] > position[e.source.removeprefix("paper_repro.")]]
    assert not late, f"docs/contracts.md lists a module before one it imports: {late}"


def test_pipeline_order_refuses_a_cycle():
    graph = [Edge("a", "b", False), Edge("b", "a", True)]
    with pytest.raises(ValueError, match="cycle"):
        import_graph.pipeline_order(["a", "b"], graph)
    assert import_graph.pipeline_order(["a", "b"], graph[:1]) == ["b", "a"]
