"""The audit registry: the contracted claim ids, the JSON schema, freshness of the committed
figures/audit.json, checks that flip when fed other data, and `paper-repro audit --only`."""

import contextlib
import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from paper_repro import audit, paper
from paper_repro.audit import examples_closed_loop

ROOT = Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "figures" / "audit.json"

# The ids the audit issue (docs/contracts.md, "Audit JSON") requires for both examples.
REQUIRED_PER_EXAMPLE = (
    "modes_controllable", "common_G0_exists", "published_G0_solves_equations", "published_G0_B_zero",
    "published_Gd_equals_I_plus_mu_G0", "published_Gd_B_equals_B", "published_Gd_degree", "published_Gd_anti_hurwitz",
    "stated_mu_admissible", "published_P_positive_definite", "published_P_Gd_monotone", "published_P_structure",
    "published_gains_satisfy_lmi", "rederived_design", "closed_loop_published", "closed_loop_rederived",
    "settling_time_bound", "disturbance_condition",
)
REQUIRED = tuple(f"ex{k}.{name}" for k in (1, 2) for name in REQUIRED_PER_EXAMPLE)

# Freshness tolerance: audit.clean writes every float to 6 significant digits (a shorter repr only
# drops trailing zeros: 0.5 = 0.500000), which may move by one unit in the last digit between
# machines: WRITTEN_RTOL = 1e-5 relative. Simulation-derived values are written to 3 digits
# (audit.SIM_DIGITS); they belong to the claims compared loosely below. ATOL covers round-off-level
# values (residuals ~1e-17) whose digits are noise.
WRITTEN_RTOL = 1e-5
ATOL = 1e-12
# Simulation-derived evidence (closed loops, settling times) is compared loosely: a run that ends in
# chattering near x = 0 (Example 2's printed gains read as 1e3) or is capped at max_steps has
# final values at the 1e-9 level and end times set by the step count, which move with the last bits
# of the floating point (another CPU's BLAS, a change to the norm's evaluation order). Their
# verdicts are still compared exactly.
SIM_CLAIMS = ("closed_loop_published", "closed_loop_rederived", "settling_time_bound", "corrected_lyapunov_decay",
              "corrected_finite_time_stability", "corrected_ilf_dynamics", "corrected_mdt", "corrected_sddt",
              "corrected_adt")
SIM_RTOL, SIM_ATOL = 0.1, 1e-6
# Solver-derived evidence (LMI solutions, their eigenvalue margins near the solver's tolerance,
# bisection brackets, local maximizations) moves with the interior point iterations' rounding:
# 1 % relative, and 1e-5 absolute for margins that sit at the solver's tolerance.
SOLVER_CLAIMS = ("rederived_design", "published_gains_satisfy_lmi", "disturbance_condition", "adt_gamma_at_mu_zero",
                 "eq_u_dilation_argument", "control_bound_sampled",  # these two sample the re-derived designs
                 "corrected_system", "corrected_hypotheses", "corrected_gamma")
SOLVER_RTOL, SOLVER_ATOL = 1e-2, 1e-5


@pytest.fixture(scope="module")
def fresh():
    """One full audit per test session module (~30 s)."""
    return audit.run_audit().to_json()


def test_required_ids_exist():
    ids = audit.claim_ids()
    assert len(ids) == len(set(ids)), "duplicate claim ids"
    missing = [i for i in REQUIRED if i not in ids]
    assert not missing, missing
    assert all(i.split(".")[0] in ("ex1", "ex2", "paper") for i in ids)


def test_schema(fresh):
    assert fresh["schema"] == audit.SCHEMA == "paper-repro/audit/1"
    assert [c["id"] for c in fresh["claims"]] == list(audit.claim_ids())
    for c in fresh["claims"]:
        assert set(c) == {"id", "where", "statement", "method", "verdict", "evidence", "reproduce"}, c["id"]
        assert c["verdict"] in audit.VERDICTS, c["id"]
        assert all(isinstance(c[k], str) and c[k] for k in ("where", "statement", "method")), c["id"]
        assert isinstance(c["evidence"], dict) and c["evidence"], c["id"]
        assert c["reproduce"].startswith(("paper-repro audit --only ", "python -m paper_repro.proofs.")), c["id"]
        json.dumps(c)  # plain JSON


def _mismatches(a, b, path="$", *, rtol_floor=0.0, atol=ATOL):
    """Where two JSON values differ: structure, strings, bools and ints exactly; floats within one
    unit of the 6th significant digit (WRITTEN_RTOL relative, at least ``rtol_floor``) plus ``atol``."""
    more = dict(rtol_floor=rtol_floor, atol=atol)
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a.keys() ^ b.keys())}"]
        return [m for k in a for m in _mismatches(a[k], b[k], f"{path}.{k}", **more)]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in _mismatches(x, y, f"{path}[{i}]", **more)]
    if isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool) or \
            isinstance(b, float) and isinstance(a, (int, float)) and not isinstance(a, bool):
        rtol = max(WRITTEN_RTOL, rtol_floor)
        ok = abs(a - b) <= rtol * max(abs(a), abs(b)) + atol
        return [] if ok else [f"{path}: {a} != {b} (rtol {rtol:g})"]
    return [] if type(a) is type(b) and a == b else [f"{path}: {a!r} != {b!r}"]


def test_comparer_can_fail():
    assert not _mismatches({"a": [1.23, "x", True, None]}, {"a": [1.23, "x", True, None]})
    assert _mismatches({"a": 0.5}, {"a": 0.6})  # 0.5 was written as 0.500000
    assert not _mismatches({"a": 1.23456}, {"a": 1.23457})  # one unit in the 6th digit
    assert _mismatches({"a": 1.23456}, {"a": 1.23476})
    assert _mismatches({"a": True}, {"a": 1}) and _mismatches({"a": 1}, {"b": 1})
    assert _mismatches([1.0, 2.0], [1.0]) and _mismatches("holds", "fails")
    assert _mismatches({"a": 8.79}, {"a": 9.36}) and not _mismatches({"a": 8.79}, {"a": 8.8}, rtol_floor=SOLVER_RTOL)
    assert not _mismatches({"a": 8.79}, {"a": 9.36}, rtol_floor=SIM_RTOL)
    assert _mismatches({"a": 8.79}, {"a": 11.0}, rtol_floor=SIM_RTOL)


def test_committed_audit_is_fresh(fresh):
    """figures/audit.json (`make audit`) must show the verdicts and evidence a fresh run gives."""
    committed = json.loads(COMMITTED.read_text())
    assert [c["id"] for c in committed["claims"]] == [c["id"] for c in fresh["claims"]], "run `make audit`"
    verdicts = {c["id"]: c["verdict"] for c in committed["claims"]}
    assert verdicts == {c["id"]: c["verdict"] for c in fresh["claims"]}, "stale verdicts: run `make audit`"
    problems = []
    for c, f in zip(committed["claims"], fresh["claims"]):
        name = c["id"].split(".", 1)[1]
        tol = (dict(rtol_floor=SIM_RTOL, atol=SIM_ATOL) if name in SIM_CLAIMS else
               dict(rtol_floor=SOLVER_RTOL, atol=SOLVER_ATOL) if name in SOLVER_CLAIMS else {})
        problems += _mismatches(c, f, f"$.{c['id']}", **tol)
    assert not problems, "stale evidence (run `make audit`):\n" + "\n".join(problems[:20])


def test_committed_markdown_lists_every_claim(fresh):
    text = (ROOT / "AUDIT.md").read_text()
    for c in fresh["claims"]:
        assert f"| `{c['id']}` | **{c['verdict']}** |" in text, c["id"]


# --- the checks can fail: other data, other verdicts ---------------------------------------------
@contextlib.contextmanager
def _patched(obj, **changes):
    """Temporarily replace fields of a frozen dataclass (the paper's printed data)."""
    old = {k: getattr(obj, k) for k in changes}
    for k, v in changes.items():
        object.__setattr__(obj, k, v)
    try:
        yield
    finally:
        for k, v in old.items():
            object.__setattr__(obj, k, v)


def _verdict(claim_id: str) -> str:
    (c,) = audit.run_audit(only=(claim_id,)).claims
    return c.verdict


def _printed(like: paper.Printed, rows) -> paper.Printed:
    return dataclasses.replace(like, entries=tuple(tuple(str(e) for e in row) for row in rows))


def test_published_G0_check_holds_for_a_solution():
    """With both modes equal to mode 1 and G0 a solution of mode 1 (exact, minimum norm), the
    printed-G0 check flips from fails to holds."""
    from paper_repro.homogeneity import solve_per_mode

    ex = paper.example(1)
    assert _verdict("ex1.published_G0_solves_equations") == "fails"
    G0 = solve_per_mode(paper.example_system(1, disturbance_reading="both_inputs"))[0].exact.G0
    with _patched(ex, A=(ex.A[0], ex.A[0]), B=(ex.B[0], ex.B[0]), G0=_printed(ex.G0, G0.tolist())):
        assert _verdict("ex1.published_G0_solves_equations") == "holds"
        assert _verdict("ex1.published_G0_B_zero") == "holds"
    assert _verdict("ex1.published_G0_solves_equations") == "fails"


def test_published_Gd_check_holds_for_I_plus_mu_G0():
    ex = paper.example(1)
    mu = ex.mu.numerals_exact()
    G0 = ex.G0.numerals_exact()
    Gd = [[(1 if i == j else 0) + mu * G0[i, j] for j in range(ex.n)] for i in range(ex.n)]
    assert _verdict("ex1.published_Gd_equals_I_plus_mu_G0") == "fails"
    with _patched(ex, Gd=_printed(ex.Gd, Gd)):
        assert _verdict("ex1.published_Gd_equals_I_plus_mu_G0") == "holds"


def test_published_gains_hold_below_their_largest_rho():
    """The printed Example 1 gains meet the LMI block for rho below both modes' largest rho (0.53 and
    1.21 in the evidence): at rho = 1/2 the verdict flips to holds."""
    ex = paper.example(1)
    assert _verdict("ex1.published_gains_satisfy_lmi") == "fails"
    with _patched(ex, rho=dataclasses.replace(ex.rho, entries="0.5")):
        assert _verdict("ex1.published_gains_satisfy_lmi") == "holds"


def test_closed_loop_rule_uses_its_threshold(monkeypatch):
    """Example 1's printed gains end at |x| ~ 0.09 |x0|: a 1e-1 convergence level would pass them."""
    assert _verdict("ex1.closed_loop_published") == "fails"
    monkeypatch.setattr(examples_closed_loop, "CONVERGED_FRACTION", 0.1)
    assert _verdict("ex1.closed_loop_published") == "holds"


@pytest.mark.parametrize("results, verdict", [
    ({"a": True, "b": True}, "holds"), ({"a": False, "b": False}, "fails"),
    ({"a": True, "b": False}, "ambiguous"), ({"a": None}, "not-checkable"), ({"a": None, "b": False}, "ambiguous"),
])
def test_over_readings(results, verdict):
    assert audit.over_readings(results) == verdict


# --- CLI ------------------------------------------------------------------------------------------
def _cli(*args):
    return subprocess.run([sys.executable, "-m", "paper_repro.cli", "audit", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)


def test_cli_only(tmp_path):
    out = _cli("--only", "ex1.modes_controllable", "--json", str(tmp_path / "a.json"))
    assert out.returncode == 0, out.stderr
    assert "ex1.modes_controllable" in out.stdout and "holds" in out.stdout
    data = json.loads((tmp_path / "a.json").read_text())
    assert [c["id"] for c in data["claims"]] == ["ex1.modes_controllable"]


def test_cli_unknown_id_exits_2_with_one_line():
    out = _cli("--only", "ex1.no_such_claim")
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and "ex1.no_such_claim" in out.stderr
    assert "Traceback" not in out.stderr


def test_sim_rounding():
    assert audit.sim(1.23456) == 1.23 and audit.sim(None) is None and math.isinf(audit.sim(math.inf))
