"""figures/: the manifest is true and says what was assumed, the tables are deterministic and list
what the audit found, the figures plot what they say. That every committed file is what a fresh run
writes is tests/test_fresh.py (the session's one ``make figures``, tests/conftest.py).
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from paper_repro.paper import figures, published
from paper_repro.paper.figures import montecarlo, style, tables as fig_tables

ROOT = Path(__file__).resolve().parent.parent
FIGURES = ROOT / "figures"
MANIFEST = FIGURES / "MANIFEST.json"


#: The tables (figures.tables.make_tables), as the session's run wrote them.
TABLES = [f"{s}.{e}" for s in ("table_matrices", "table_audit_summary") for e in ("md", "csv", "tex")]


@pytest.fixture(scope="module")
def manifest():
    return json.loads(MANIFEST.read_text())


def test_tables_are_deterministic(fresh_run, audit_report, tmp_path):
    """The tables again, in this process, from the session's audit: the same bytes as the session's run."""
    again = figures.make_tables(outdir=tmp_path, audit_rows=fig_tables.audit_summary_rows(audit_report))
    assert sorted(a.file for a in again) == sorted(TABLES)
    for a in again:
        assert (tmp_path / a.file).read_bytes() == (fresh_run.figures / a.file).read_bytes(), a.file


def test_audit_summary_lists_every_claim(fresh_run):
    from paper_repro.paper import audit

    rows = (fresh_run.figures / "table_audit_summary.csv").read_text().splitlines()
    assert rows[0] == "claim,verdict,where"
    assert [r.split(",")[0] for r in rows[1:]] == list(audit.claim_ids())


def test_table_matrices_holds_the_printed_gains(fresh_run):
    text = (fresh_run.figures / "table_matrices.md").read_text()
    for k in (1, 2):
        # the first printed entry of K_1 appears (as printed, without prefactor, for Example 1)
        assert f"| {k} | rederived |" in text
    assert published.example(1).K[0].entries[0][0] in text
    assert "published (K0_zero, e3_constant)" in text and "published (K0_zero, matlab_1e3)" in text


def test_manifest_structure(manifest):
    assert [e["file"] for e in manifest] == sorted(e["file"] for e in manifest)
    for e in manifest:
        assert set(e) >= {"file", "paper_label", "variant", "command", "sha256", "caption"}
        assert e["command"] == "make figures"
        assert e["variant"] in ("published", "rederived", "corrected", None)
        if e["file"].startswith("errata."):  # one entry per erratum: the labels of the equations they correct
            assert e["paper_label"] and all(lab.startswith(("eq:", "thm:", "theorem:", "cor:", "lem"))
                                            for lab in e["paper_label"]), e
        else:
            assert e["paper_label"] in ("fig:signal1", "fig:Fig3", "fig:Fig4", None)
        path = FIGURES / e["file"]
        assert path.is_file(), e["file"]
        assert hashlib.sha256(path.read_bytes()).hexdigest() == e["sha256"], f"{e['file']}: sha256 differs"
        assert e["caption"].strip()
    labels = {(e["paper_label"], e["variant"]) for e in manifest if not isinstance(e["paper_label"], list)}
    assert ("fig:signal1", None) in labels
    for label in ("fig:Fig3", "fig:Fig4"):
        assert {(label, "published"), (label, "rederived")} <= labels
    stems = {e["file"].rsplit(".", 1)[0] for e in manifest if e["file"].endswith((".png", ".pdf"))}
    files = {e["file"] for e in manifest}
    assert all(f"{s}.png" in files and f"{s}.pdf" in files for s in stems)
    assert {"fig_signal1", "fig3_published", "fig3_rederived", "fig4_published", "fig4_rederived", "lyapunov_ex1",
            "lyapunov_ex2", "montecarlo_settling"} <= stems


def test_manifest_says_what_was_assumed(manifest):
    by_file = {e["file"]: e for e in manifest}
    fig4 = by_file["fig4_published.png"]
    for reading in published.example(2).prefactor_readings:
        assert reading.description in fig4["readings"]
    assert "unpublished" in by_file["fig_signal1.png"]["caption"]
    readme = (FIGURES / "README.md").read_text()
    assert all(f"`{f}`" in readme for f in by_file if f != "README.md")


def test_pdfs_are_small(manifest):
    for e in manifest:
        if e["file"].endswith(".pdf"):
            assert (FIGURES / e["file"]).stat().st_size < 200_000, e["file"]


def test_single_mode_runs_respect_the_finite_time_bound():
    """Without switching each mode's closed loop is homogeneous for its own Gd_i, so eq:finite_time_stability
    must hold (within the sample spacing h); with switching the per-mode design is not covered."""
    setup = montecarlo.MonteCarloSetup(n_switched=2, n_constant_per_mode=4, t_final=7.0, seed=3)
    mc = montecarlo.monte_carlo(setup)
    single = mc.group != "switched"
    assert single.sum() == 8
    assert np.all(np.isfinite(mc.measured[single]))
    assert np.all(mc.measured[single] <= mc.bound[single] + setup.h)


def test_formatting_helpers():
    assert style.tex_power(1e-6) == "10^{-6}"
    assert fig_tables._tex_escape("a_b^{c} & 5%") == r"a\_b\textasciicircum{}\{c\} \& 5\%"
    assert fig_tables._cell(np.array([[1.0, -0.0], [2.5, 1e-7]]), fmt="md") == "[1, 0; 2.5, 1e-07]"
    assert fig_tables._cell(True, fmt="csv") == "yes" and fig_tables._cell(None, fmt="tex") == ""


def _lines(ax) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {line.get_label(): (np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
            for line in ax.get_lines()}


def test_signal_figure_plots_the_documented_switching_signal():
    """fig:signal1 rendered: each axis holds one step line whose corners are the periodic schedule
    (mode 0, 1, 0, ... every SWITCHING_PERIOD seconds from t = 0 to the horizon), independently rebuilt."""
    import matplotlib

    from paper_repro.paper import scenarios
    from paper_repro.paper.figures import signal

    with matplotlib.rc_context(style.STYLE):
        fig = signal.draw_signal()
    try:
        for ax, k in zip(fig.axes, (1, 2)):
            (t, y), = _lines(ax).values()
            T, horizon = scenarios.SWITCHING_PERIOD, scenarios.HORIZON[k]
            starts = np.arange(0.0, horizon, T)
            np.testing.assert_allclose(t, np.append(starts, horizon), rtol=0, atol=1e-12)
            np.testing.assert_array_equal(y, np.append(np.arange(starts.size) % 2, (starts.size - 1) % 2))
            assert ax.get_xlim() == (0.0, horizon)
    finally:
        matplotlib.pyplot.close(fig)


def test_lyapunov_figure_plots_the_runs_and_their_envelopes():
    """lyapunov_ex1 rendered: the V(t) curves are the simulated V of each variant (positive samples,
    the log axis drops zeros) and the dashed bounds are (V(0)^(-mu) + mu rho t)^(-1/mu), computed
    here from the formula, clipped at 0 where the bracket is negative (mu < 0)."""
    import matplotlib

    from paper_repro.paper import scenarios
    from paper_repro.paper.figures import lyapunov, variants

    with matplotlib.rc_context(style.STYLE):
        fig, texts = lyapunov.draw_lyapunov(k=1)
    try:
        lines = _lines(fig.axes[0])
        for v, name in ((scenarios.rederived_variant(1), "re-derived"),
                        (variants.published(1)[0], f"published ({variants.reading_tags(variants.published(1)[0])})")):
            res = scenarios.run(v, disturbed=False)
            t, y = lines[f"{name}: V(t)"]
            keep = res.V > 0
            np.testing.assert_array_equal(t, res.t[keep])
            np.testing.assert_array_equal(y, res.V[keep])
            rho = float(np.min(v.rho))
            (tb, yb), = [xy for label, xy in lines.items() if label.startswith(f"{name}: bound")]
            grid = np.linspace(0.0, scenarios.HORIZON[1], 2001)
            with np.errstate(divide="ignore"):
                expected = np.maximum(res.V[0] ** (-v.mu) + v.mu * rho * grid, 0.0) ** (-1.0 / v.mu)
            np.testing.assert_array_equal(tb, grid[expected > 0])
            np.testing.assert_allclose(yb, expected[expected > 0], rtol=1e-12)
        assert len(texts) == 2 and all("the bound from V(0)" in s for s in texts)
    finally:
        matplotlib.pyplot.close(fig)
