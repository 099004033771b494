"""The transcription in paper_repro/paper/published.py checked against the paper's LaTeX source itself.

Each printed matrix is parsed out of the source (the bmatrix environment after the matrix name, within
the example's paragraph range) and its entry strings are compared exactly with paper.py's strings;
the recorded source lines, prefactors, parameters, x0, disturbances and figure facts are compared too.
The source is the copy shipped in the package (paper_repro/paper/data/, read by paper_repro.paper.source); its
sha256 is that of the source as given to the project, which a test checks.
"""

from __future__ import annotations

import hashlib
import re

import numpy as np
import pytest
import sympy

from paper_repro.paper import published
from paper_repro.paper import source as paper_source
from paper_repro.errors import ModelError

#: sha256 of the LaTeX source exactly as given to the project: an edit of the shipped copy fails.
SOURCE_SHA256 = "c767336258c22ceda708fd66c545bf68d0069a2f24a272099f8be92434ef5f54"


@pytest.fixture(scope="module")
def source() -> str:
    return paper_source.read_source()


def test_shipped_source_is_the_one_given():
    assert hashlib.sha256(paper_source.source_path().read_bytes()).hexdigest() == SOURCE_SHA256
    assert published.SOURCE_NAME == paper_source.SOURCE_NAME


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _example_spans(text: str) -> dict[int, tuple[int, int]]:
    """Character spans of the two examples: from each 'We consider the MIMO system with' to the next one
    (Example 1) or to the Conclusions (Example 2)."""
    sec = text.index("\\section{Simulations}")
    starts = [m.start() for m in re.finditer(re.escape("We consider the MIMO system with"), text[sec:])]
    assert len(starts) == 2, "Sec. V should hold exactly two examples"
    end = text.index("\\section{Conclusions}")
    return {1: (sec + starts[0], sec + starts[1]), 2: (sec + starts[1], end)}


def _parse_bmatrix_after(text: str, span: tuple[int, int], latex_name: str):
    """(line of the name, prefactor or None, entries) of the unique '<name> = ...\\begin{bmatrix}' in span."""
    pattern = re.compile(r"(?<![A-Za-z\\_])" + re.escape(latex_name) + r"\s*=")
    hits = [m for m in pattern.finditer(text, *span)]
    assert len(hits) == 1, f"{latex_name!r} should be defined once in the example, found {len(hits)}"
    name_end = hits[0].end()
    begin = text.index("\\begin{bmatrix}", name_end)
    end = text.index("\\end{bmatrix}", begin)
    prefactor = text[name_end:begin].strip() or None
    body = text[begin + len("\\begin{bmatrix}"):end]
    rows = [r.strip() for r in body.split("\\\\") if r.strip()]
    entries = tuple(tuple(e.strip() for e in row.split("&")) for row in rows)
    return _line_of(text, hits[0].start()), prefactor, entries


def _printed_matrices(ex: published.PaperExample) -> list[published.Printed]:
    return [*ex.A, *ex.B, *ex.K, *ex.P, ex.Gd, ex.G0]


@pytest.mark.parametrize("k", [1, 2])
def test_every_printed_matrix_matches_the_source(source, k):
    ex = published.example(k)
    span = _example_spans(source)[k]
    assert (_line_of(source, span[0]), _line_of(source, span[1]) - 1) == ex.lines
    for item in _printed_matrices(ex):
        line, prefactor, entries = _parse_bmatrix_after(source, span, item.latex)
        assert entries == item.entries, f"Example {k} {item.name}"
        assert prefactor == item.prefactor, f"Example {k} {item.name}"
        assert line == item.where.line, f"Example {k} {item.name}"


@pytest.mark.parametrize("k", [1, 2])
def test_parameters_x0_and_disturbance_match_the_source(source, k):
    ex = published.example(k)
    lines = source.splitlines()
    text = source[slice(*_example_spans(source)[k])]
    assert ex.parameters_text in lines[ex.mu.where.line - 1]
    assert ex.mu.where.line == ex.rho.where.line
    assert re.search(r"\\mu_i = (\S+) \\\)", text).group(1) == ex.mu.entries
    assert re.search(r"\\rho_i = (\S+) \\\)", text).group(1) == ex.rho.entries
    assert f"\\eqref{{{ex.control_law}}}" in ex.parameters_text

    x0_match = re.search(r"x_0 = \[(.*?)\]\^\\top", text)
    assert tuple(e.strip() for e in x0_match.group(1).split(",")) == ex.x0.entries
    assert ex.x0.latex + " = [" in lines[ex.x0.where.line - 1]

    assert ex.disturbance_text in lines[ex.disturbance_where.line - 1]
    assert ex.E_text in lines[ex.E_where.line - 1]


def test_switching_signal_and_figures_are_unpublished(source):
    lines = source.splitlines()
    sig = published.SWITCHING_SIGNAL
    assert lines[sig.where.line - 2].strip() == "\\includegraphics[width=0.45\\textwidth]{ }"
    assert sig.caption in lines[sig.where.line - 1]
    assert f"\\label{{{sig.label}}}" in lines[sig.where.line]
    for k in (1, 2):
        fig = published.example(k).figure
        assert fig.caption in lines[fig.where.line - 1]
        assert f"\\label{{{fig.label}}}" in lines[fig.where.line]
        assert [ln.strip() for ln in lines[fig.where.line - 3:fig.where.line - 1]] == \
            ["\\includegraphics[width=0.5\\textwidth]{ }"] * 2


def test_prefactor_macro_is_the_constant_e(source):
    """The reading 'e3_constant' rests on the preamble's definition of \\E."""
    assert "\\newcommand{\\E}{\\mathrm{e}}" in source.splitlines()[23]


def test_exact_and_float_accessors():
    K1 = published.example(1).K[0]
    assert K1.numerals_exact()[0, 0] == sympy.Rational(-407387, 10000)
    np.testing.assert_array_equal(K1.array(), K1.numerals())
    assert K1.shape == (2, 4)
    assert published.example(1).mu.numerals_exact() == sympy.Rational(-1, 10)
    assert published.example(1).x0.numerals_exact().shape == (4, 1)
    with pytest.raises(ModelError, match="without a prefactor"):
        K1.array(prefactor_reading="matlab_1e3")

    P1 = published.example(2).P[0]
    with pytest.raises(ModelError, match="prefactor_reading"):
        P1.array()
    assert P1.exact(prefactor_reading="e3_constant")[0, 0] == sympy.Rational(3935, 1000) * sympy.exp(3)
    # One rounding of a float product: relative 1e-15 is a few ulps.
    np.testing.assert_allclose(P1.array(prefactor_reading="e3_constant"), P1.numerals() * np.exp(3), rtol=1e-15)
    np.testing.assert_array_equal(P1.array(prefactor_reading="matlab_1e3"), P1.numerals() * 1000.0)


def test_disturbance_readings_shapes_and_values():
    t = np.linspace(0.0, 2.0, 7)
    r1 = published.example(1).disturbance("both_inputs")
    assert r1.omega(0.3).shape == (1,) and r1.omega(t).shape == (7, 1)
    np.testing.assert_array_equal(r1.omega(t)[:, 0], 0.8 * np.sin(10 * t))
    B1 = published.example(1).B[0].numerals_exact()
    assert r1.E_from_B(B1) == sympy.Matrix([0, 0, 0, 3])
    assert published.example(1).disturbance("first_input").E_from_B(B1) == sympy.Matrix([0, 0, 0, 1])
    with pytest.raises(ModelError, match="disturbance_reading"):
        published.example(1).disturbance(None)

    r2 = published.example(2).disturbance()
    assert r2.p == 4 and r2.omega(t).shape == (7, 4)
    assert r2.E_from_B(published.example(2).B[0].numerals_exact()) == sympy.eye(4)
    # Each printed amplitude bounds its component and is reached on a fine grid (to 1e-6 relative).
    tt = np.linspace(0.0, 2 * np.pi, 200001)
    np.testing.assert_allclose(np.abs(r2.omega(tt)).max(axis=0), np.array(r2.amplitude, dtype=float), rtol=1e-6)


def test_unknown_example():
    with pytest.raises(ModelError):
        published.example(3)


@pytest.mark.parametrize("k,reading", [(1, "both_inputs"), (1, "first_input"), (2, None)])
def test_example_system(k, reading):
    pytest.importorskip("paper_repro.model")
    ex = published.example(k)
    system = published.example_system(k, disturbance_reading=reading)
    assert (system.n, system.m, system.N) == (4, 2, 2)
    assert system.p == ex.disturbance(reading).p
    for mode, A, B in zip(system.modes, ex.A, ex.B):
        np.testing.assert_array_equal(mode.A, A.numerals())
        np.testing.assert_array_equal(mode.B, B.numerals())
