"""The corrected examples (paper_repro.paper.corrected, corrected_runs, audit.corrected) and the certified
bounds of eq:Vssp / eq:ILF_emode (paper_repro.dwell.certified_*).

The claims are read from the session's audit (tests/conftest.py's ``audit_report``: the fresh
``make figures`` run of the session, whose audit evaluates every claim): computing them here again
took ~30 s of CPU in this process's workers, the same numbers the session's run computes. So are the
library's objects the tests check (the corrected designs, the Example 1 batch, the dwell-time
analysis: ``run_objects``, as the session's run computed them, pickled by tests/session_run.py;
~6 s of CPU here otherwise)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import sympy

from paper_repro import dwell
from paper_repro.errors import ModelError


@pytest.fixture(scope="module")
def run_objects(fresh_run) -> dict:
    """{"design": {k: corrected.corrected_design(k)}, "ex1_batch": ..., "dwell_analysis": ...} of the session's run."""
    return pickle.loads((fresh_run.folder / "corrected.pickle").read_bytes())


@pytest.fixture(scope="module")
def claim(audit_report):
    """The session's audit claim of a given id."""
    by_id = {c.id: c for c in audit_report.claims}
    return by_id.__getitem__


def test_corrected_systems_and_designs_meet_the_hypotheses(claim, run_objects):
    for k in (1, 2):
        for name in ("system", "hypotheses"):
            c = claim(f"ex{k}.corrected_{name}")
            assert c.verdict == "holds", (c.id, c.evidence)
    cd1, cd2 = run_objects["design"][1], run_objects["design"][2]
    assert cd1.lyapunov == "common" and cd1.mu == sympy.Rational(-1, 10)
    assert cd2.lyapunov == "multiple" and 0 < cd2.mu < 1 and cd2.homogenization.mu_interval.contains(cd2.mu_float)
    assert not cd2.homogenization.mu_interval.contains(1.0)  # why the stated mu = 1 had to go
    # rho = 2 kept only if feasible; otherwise the design is at the largest rho shown feasible and says so
    assert (cd1.rho == 2.0) or ("instead of the stated 2" in cd1.rule and cd1.rho < 2.0)


def test_example1_batch_spans_six_decades_and_meets_theorem1(claim, run_objects):
    b = run_objects["ex1_batch"]
    r = np.linalg.norm(b.x0, axis=1)
    assert b.x0.shape[0] >= 1000 and np.log10(r.max() / r.min()) >= 5.9
    for name in ("lyapunov_decay", "finite_time_stability"):
        c = claim(f"ex1.corrected_{name}")
        assert c.verdict == "holds" and c.evidence["violations"] == 0, c.evidence
    assert np.all(b.measured - b.h <= b.bound) and not np.any(np.isnan(b.measured))


def test_certified_gamma_brackets_the_sampled_one(claim, run_objects):
    a = run_objects["dwell_analysis"]
    j = a.jump
    assert j.gamma_attained <= j.gamma_upper <= j.gamma_attained * (1 + 1e-6)
    assert a.sampled_gamma <= j.gamma_upper  # the sampled sup is attained, so below a true upper bound
    n = a.norms
    assert n.c1_lower <= n.c1_attained <= n.c1_lower * (1 + 1e-5) and n.c2_attained <= n.c2_upper
    assert claim("ex2.corrected_gamma").verdict == "holds"


def test_certified_ratio_is_an_upper_bound_a_search_cannot_beat():
    rng = np.random.default_rng(3)
    Gd = sympy.Matrix([[1, sympy.Rational(1, 3)], [0, 2]])
    G = np.array(Gd.tolist(), dtype=float)
    A, B = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
    P1, P2 = A @ A.T + np.eye(2), B @ B.T + 0.5 * np.eye(2)
    r = dwell.certified_ratio(P1, P2, Gd_exact=Gd)
    sampled = dwell.jump_bound([P1, P2], Gd=G, mu=1.0, n_samples=2000, n_starts=4).ratios[0, 1]
    assert sampled <= r.upper and r.upper <= sampled * (1 + 1e-6)
    with pytest.raises(ModelError, match="rational"):
        dwell.certified_ratio(P1, P2, Gd_exact=sympy.Matrix([[1, 1], [1, 3]]))  # eigenvalues 2 +- sqrt(2)


def test_theorem3_checks_on_the_corrected_example2(claim):
    ilf = claim("ex2.corrected_ilf_dynamics")
    assert ilf.verdict == "holds", ilf.evidence
    assert all(row["jumps_above_gamma"] == 0 for row in ilf.evidence["per_signal"])
    sddt = claim("ex2.corrected_sddt")
    assert sddt.verdict == "holds" and sddt.evidence["per_signal"][0]["fraction_of_switches_with_increase"] == 0


def test_mdt_first_switch_claim_fails_by_the_flow_alone(claim, run_objects):
    """The proof's 'for any initial conditions and k = 1, V(t1) <= (mu rho tau gamma/(gamma-1))^(-1/mu)'
    cannot hold for large V0: eq:ILF_Dynamics alone allows V(t1) up to (V0^-mu + mu rho tau)^(-1/mu),
    which tends to (mu rho tau)^(-1/mu) > the claimed level as V0 grows; the audit finds runs above it."""
    c = claim("ex2.corrected_mdt")
    assert c.verdict == "fails" and c.evidence["printed_bound_violations"] == 0
    w = c.evidence["k1_worst"]
    a = run_objects["dwell_analysis"]
    flow_limit = (a.mu * a.rho_min * w["tau"]) ** (-1 / a.mu)
    assert w["claimed_level"] < w["V_at_t1_adaptive"] <= flow_limit


def test_adt_at_mu_zero_holds_above_tau_d(claim):
    c = claim("ex2.corrected_adt")
    assert c.verdict == "holds" and c.evidence["per_signal"][0]["rate_of_the_bound"] > 0
