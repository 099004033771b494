"""The documented choices of paper_repro.paper.scenarios: which variants exist and what the rules pick."""

import numpy as np
import pytest

from paper_repro.paper import published, scenarios


@pytest.mark.parametrize("k", [1, 2])
def test_published_variants_cover_every_reading_primary_first(k):
    ex = published.example(k)
    variants = scenarios.published_variants(k)
    n_pref = max(1, len(ex.prefactor_readings))
    assert len(variants) == len(ex.disturbance_readings) * 2 * n_pref
    assert variants[0].name.startswith(f"ex{k}.published.K0_zero")
    assert len({v.name for v in variants}) == len(variants)
    for v in variants:
        assert v.kind == "published" and v.assumptions
        # the printed K_i enter the controller unchanged (up to the prefactor reading)
        assert len(v.controller.K) == ex.N


def test_rederived_rules():
    r1, r2 = scenarios.rederived(1), scenarios.rederived(2)
    # Example 1: stated mu = -1/10 admissible for the per-mode G0_i; Example 2: mu = 1 is not
    assert r1.mu == pytest.approx(-0.1, abs=0) and not r1.covered_by_paper
    assert r2.mu == pytest.approx(0.25, rel=1e-12) and "instead of the stated 1" in r2.rule
    for r in (r1, r2):
        assert r.design.certified
        for Gd in (md.Gd for md in r.design.modes):
            assert np.linalg.eigvals(Gd).real.min() >= scenarios.MIN_GD_EIG - 1e-12


def test_rederived_example1_settles_without_disturbance():
    v = scenarios.rederived_variant(1)
    res = scenarios.run(v, disturbed=False)
    assert res.stop_reason in ("settled", "t_final")
    assert np.linalg.norm(res.x[-1]) < 1e-3 * np.linalg.norm(res.x[0])
