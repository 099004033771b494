"""The audit registry: the contracted claim ids, the JSON schema, coverage of every label of the
source, the signal families of the simulation-based claims, the comparison of an audit JSON with a
fresh one (which tests/test_fresh.py applies to figures/audit.json), checks that flip when fed other
data, and `paper-repro audit --only`."""

import contextlib
import dataclasses
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paper_repro.paper import audit, published, scenarios
from paper_repro.paper.audit import trajectories
from paper_repro.paper.audit.examples_closed_loop import common_verdict

from compare import RESIDUAL_KEYS, SIMULATED, SOLVER_RTOL, Rule, audit_mismatches, is_number, json_mismatches
from paper_repro.paper.audit.findings import ROOT_CAUSES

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

@pytest.fixture(scope="module")
def fresh(audit_report):
    """The session's full audit (tests/conftest.py), as its JSON."""
    return audit_report.to_json()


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
        base = {"id", "kind", "where", "statement", "method", "verdict", "evidence", "reproduce"}
        finding = {"severity", "root_cause", "root_causes"} if c["verdict"] in ("fails", "ambiguous") else set()
        assert set(c) == base | finding, c["id"]
        assert c["kind"] in ("paper", "diagnostic", "corrected", "package"), c["id"]
        if finding:
            assert c["severity"] in ("substantive", "consequential", "minor"), c["id"]
            assert c["root_causes"] and c["root_cause"] == c["root_causes"][0], c["id"]
            assert set(c["root_causes"]) <= set(fresh["root_causes"]), c["id"]
        assert c["verdict"] in audit.VERDICTS, c["id"]
        assert all(isinstance(c[k], str) and c[k] for k in ("where", "statement", "method")), c["id"]
        assert isinstance(c["evidence"], dict) and c["evidence"], c["id"]
        assert c["reproduce"].startswith(("paper-repro audit --only ", "python -m paper_repro.proofs.")), c["id"]
        json.dumps(c)  # plain JSON


def test_comparer_can_fail():
    assert not json_mismatches({"a": [1.23, "x", True, None]}, {"a": [1.23, "x", True, None]})
    assert json_mismatches({"a": 0.5}, {"a": 0.6})  # 0.5 was written as 0.500000
    assert not json_mismatches({"a": 1.23456}, {"a": 1.23457})  # one unit in the 6th digit
    assert json_mismatches({"a": 1.23456}, {"a": 1.23476})
    assert json_mismatches({"a": True}, {"a": 1}) and json_mismatches({"a": 1}, {"b": 1})
    assert json_mismatches([1.0, 2.0], [1.0]) and json_mismatches("holds", "fails")
    assert json_mismatches({"a": 8.79}, {"a": 9.36}) and not json_mismatches({"a": 8.79}, {"a": 8.8}, rule=Rule(SOLVER_RTOL))
    # simulation-derived: a state value at SIM_RTOL, a step count in the band, never an exact int
    assert not json_mismatches({"V": 8.22834}, {"V": 8.22835}, rule=SIMULATED)
    assert json_mismatches({"V": 8.22834}, {"V": 8.22934}, rule=SIMULATED)  # 1.2e-4
    assert not json_mismatches({"n_steps": 1876}, {"n_steps": 1886}, rule=SIMULATED)
    assert json_mismatches({"n_steps": 1876}, {"n_steps": 2300}, rule=SIMULATED)
    assert json_mismatches({"n_steps": 1876}, {"n_steps": 1886})  # elsewhere ints are exact
    capped = {"capped": True, "t_end": 1.84661, "max_V_over_envelope": 0.711353}
    assert not json_mismatches(capped, dict(capped, t_end=1.87), rule=SIMULATED)
    assert json_mismatches(capped, dict(capped, t_end=2.3), rule=SIMULATED)
    assert json_mismatches(dict(capped, capped=False), dict(capped, capped=False, t_end=1.87), rule=SIMULATED)
    assert not json_mismatches({"at_time": 0.366}, {"at_time": 0.365585}, rule=SIMULATED)
    assert json_mismatches({"at_time": 0.366}, {"at_time": 0.368}, rule=SIMULATED)
    assert not json_mismatches({"max_excess": 5.55e-17}, {"max_excess": 0.0}, rule=SIMULATED)
    assert json_mismatches({"max_excess": 5.2e-4}, {"max_excess": 5.3e-4}, rule=SIMULATED)


def _leaves(obj, path=()):
    """(path, value) of every number in a JSON value, with the keys and capped flags above it."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, path + ((k, obj.get("capped") is True),))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _leaves(v, path + ((i, False),))
    elif is_number(obj):
        yield path, obj


def _set(obj, path, value):
    for k, _ in path[:-1]:
        obj = obj[k]
    obj[path[-1][0]] = value


def test_comparer_catches_a_change_beyond_the_tolerance():
    """Each kind of simulation-derived number of the committed audit, perturbed beyond its tolerance,
    is caught; within it (a last-bit difference), it is not; a verdict is caught exactly."""
    committed = json.loads(COMMITTED.read_text())
    assert not audit_mismatches(committed, committed)
    claims = [c for c in committed["claims"] if "per_signal" in c["evidence"]]
    kinds = {}
    for c in claims:
        for path, value in _leaves(c["evidence"], (("evidence", False),)):
            key = next(k for k, _ in reversed(path) if isinstance(k, str))
            capped = any(flag for _, flag in path)
            kind = "diagnostic" if capped or key == "n_steps" else key if key in ("at_time", *RESIDUAL_KEYS) else "state"
            if value and kind not in kinds:
                kinds[kind] = (c["id"], path, value, SIMULATED.tolerance(key, capped))
    assert set(kinds) == {"state", "diagnostic", "at_time", "max_excess", "max_relative_error"}, set(kinds)
    for kind, (cid, path, value, (rtol, atol)) in kinds.items():
        for factor, caught in ((3.0, True), (0.3, False)):
            changed = json.loads(json.dumps(committed))
            claim = next(c for c in changed["claims"] if c["id"] == cid)
            step = factor * (rtol * abs(value) + atol)
            _set(claim, path, type(value)(round(value + step)) if isinstance(value, int) else value + step)
            found = audit_mismatches(committed, changed)
            assert bool(found) is caught, (kind, cid, path, value, factor, found)
    changed = json.loads(json.dumps(committed))
    changed["claims"][0]["verdict"] = "holds" if changed["claims"][0]["verdict"] != "holds" else "fails"
    assert audit_mismatches(committed, changed)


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


def _printed(like: published.Printed, rows) -> published.Printed:
    return dataclasses.replace(like, entries=tuple(tuple(str(e) for e in row) for row in rows))


def test_published_G0_check_holds_for_a_solution():
    """With both modes equal to mode 1 and G0 a solution of mode 1 (exact, minimum norm), the
    printed-G0 check flips from fails to holds."""
    from paper_repro.homogeneity import solve_per_mode

    ex = published.example(1)
    assert _verdict("ex1.published_G0_solves_equations") == "fails"
    G0 = solve_per_mode(published.example_system(1, disturbance_reading="both_inputs"))[0].exact.G0
    with _patched(ex, A=(ex.A[0], ex.A[0]), B=(ex.B[0], ex.B[0]), G0=_printed(ex.G0, G0.tolist())):
        assert _verdict("ex1.published_G0_solves_equations") == "holds"
        assert _verdict("ex1.published_G0_B_zero") == "holds"
    assert _verdict("ex1.published_G0_solves_equations") == "fails"


def test_published_Gd_check_holds_for_I_plus_mu_G0():
    ex = published.example(1)
    mu = ex.mu.numerals_exact()
    G0 = ex.G0.numerals_exact()
    Gd = [[(1 if i == j else 0) + mu * G0[i, j] for j in range(ex.n)] for i in range(ex.n)]
    assert _verdict("ex1.published_Gd_equals_I_plus_mu_G0") == "fails"
    with _patched(ex, Gd=_printed(ex.Gd, Gd)):
        assert _verdict("ex1.published_Gd_equals_I_plus_mu_G0") == "holds"


def test_published_gains_hold_below_their_largest_rho():
    """The printed Example 1 gains meet the LMI block for rho below both modes' largest rho (0.53 and
    1.21 in the evidence): at rho = 1/2 the verdict flips to holds."""
    ex = published.example(1)
    assert _verdict("ex1.published_gains_satisfy_lmi") == "fails"
    with _patched(ex, rho=dataclasses.replace(ex.rho, entries="0.5")):
        assert _verdict("ex1.published_gains_satisfy_lmi") == "holds"


# --- the trajectory criteria decide what they should, on synthetic records ----------------------
class _Run:
    """A stand-in for SimulationResult with the fields the criteria read."""

    def __init__(self, t, V, stop_reason="t_final"):
        self.t, self.V = np.asarray(t, float), np.asarray(V, float)
        self.x = self.V[:, None] * np.ones((1, 2))
        self.sigma = np.zeros(self.t.size, dtype=int)
        self.stop_reason, self.n_steps, self.method = stop_reason, self.t.size, "synthetic"


def _exact_fts(v0, mu, rho, t):
    return np.maximum(v0 ** -mu + mu * rho * t, 0.0) ** (-1 / mu)


def test_finite_time_criterion_reaches_the_floor_and_fails_past_the_bound():
    t = np.linspace(0, 3, 3001)
    reached = trajectories.finite_time(_Run(t, _exact_fts(1.0, -0.5, 1.0, t)), mu=-0.5, rho=1.0, bound_applies=True)
    assert reached.holds is True
    # V stalls at 1e-3: the bound 2 s passes within the record without the floor: fails
    stalled = np.maximum(_exact_fts(1.0, -0.5, 1.0, t), 1e-3)
    assert trajectories.finite_time(_Run(t, stalled), mu=-0.5, rho=1.0, bound_applies=True).holds is False
    # the same record without a bound that applies, or ending before the bound: not decided
    assert trajectories.finite_time(_Run(t, stalled), mu=-0.5, rho=1.0, bound_applies=False).holds is None
    short = t <= 1.5
    assert trajectories.finite_time(_Run(t[short], stalled[short]), mu=-0.5, rho=1.0, bound_applies=True).holds is None
    # a record that ends between the floors (2e-6 reached, 5e-7 not) is threshold-dependent
    between = np.maximum(_exact_fts(1.0, -0.5, 1.0, t), 1e-6)
    assert trajectories.finite_time(_Run(t, between), mu=-0.5, rho=1.0, bound_applies=True).holds == "ambiguous"


def test_envelope_and_disturbed_criteria_can_fail():
    t = np.linspace(0, 5, 501)
    inside = _Run(t, 0.5 * np.minimum((0.5 * np.maximum(t, 1e-9)) ** -2, 10.0))
    assert trajectories.fixed_time_envelope(inside, mu=0.5, rho=1.0).holds is True
    outside = _Run(t, np.full(t.size, 0.5))  # above (mu rho t)^{-1/mu} = 4/t^2 once t > 2.83
    assert trajectories.fixed_time_envelope(outside, mu=0.5, rho=1.0).holds is False
    assert trajectories.at_origin_under_disturbance(_Run(t, np.full(t.size, 1e-2)), horizon=5.0, V0=1.0).holds \
        is False
    assert trajectories.at_origin_under_disturbance(_Run(t, 1e-8 * np.ones(t.size)), horizon=5.0, V0=1.0).holds \
        is True
    capped = _Run(t[:100], np.full(100, 1e-2), stop_reason="max_steps")
    assert trajectories.at_origin_under_disturbance(capped, horizon=5.0, V0=1.0).holds is None
    # at the smallest floor to the integrator's accuracy: at it, as every floor test counts it (FLOOR_RTOL)
    at_floor = _Run(t, np.full(t.size, min(scenarios.FLOOR_FRACTIONS) * (1 + trajectories.FLOOR_RTOL / 10)))
    assert trajectories.at_origin_under_disturbance(at_floor, horizon=5.0, V0=1.0).holds is True


@pytest.mark.parametrize("results, verdict", [
    ({"a": True, "b": True}, "holds"), ({"a": False, "b": False}, "fails"),
    ({"a": True, "b": False}, "ambiguous"), ({"a": None}, "not-checkable"), ({"a": None, "b": False}, "ambiguous"),
    ({}, "not-checkable"),
])
def test_over_readings(results, verdict):
    assert audit.over_readings(results) == verdict


def test_no_evidence_is_not_checkable_whichever_combiner():
    """The three ways verdicts are combined (over readings, over signals, a common word) agree that
    no evidence at all decides nothing."""
    assert audit.over_readings({}) == common_verdict([]) == trajectories.for_every_signal([]) == "not-checkable"


# --- CLI ------------------------------------------------------------------------------------------
def test_cli_only(tmp_path, capsys, monkeypatch):
    """``audit --only``, called in this process (a process of its own would import the numerics again,
    ~2.5 s of its ~4 s; the CLI as a process: tests/test_wheel.py and test_cli_refuses_bad_input_... below),
    with the claims computed here (no worker pool in a test worker): the claims asked for, in that order,
    each printed in full and readable (not raw JSON), and only they in --json."""
    from paper_repro.cli import main
    from paper_repro.paper import pool

    monkeypatch.setattr(pool, "WORKERS", 1)
    code = main(["audit", "--only", "ex1.modes_controllable", "paper.sddt_dwell_time_formula", "--json",
                 str(tmp_path / "a.json")])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "ex1.modes_controllable: holds" in out.out
    for part in ("statement:", "method:", "paper.sddt_dwell_time_formula: fails (consequential, root cause "
                 "sddt_rho_min)", "finding:", "evidence:", "derived_bound:"):
        assert part in out.out, part
    assert not out.out.lstrip().startswith("{")
    data = json.loads((tmp_path / "a.json").read_text())
    assert [c["id"] for c in data["claims"]] == ["ex1.modes_controllable", "paper.sddt_dwell_time_formula"]


HEAVY = ("cvxpy", "sympy", "matplotlib", "scipy", "control", "numba", "paper_repro.paper.audit")


def test_cli_refuses_bad_input_before_loading_the_audit(tmp_path):
    """An unknown id (with the nearest ids), --readme with --only, an unwritable output, and --list answer
    from the light id list: exit 2 (0 for --list), one line, no traceback, and none of the numerics loaded
    (the audit's import takes ~2 s; this path ~0.2 s)."""
    cases = ((["--only", "ex1.modes_controlable", "ex1.nope"], 2), (["--only", "ex1.modes_controllable", "--readme",
             "README.md"], 2), (["--only", "ex1.modes_controllable", "--json", str(tmp_path)], 2),
             (["--readme", str(tmp_path / "missing.md")], 2), (["--list"], 0))
    code = ("import sys\nfrom paper_repro.cli import main\n"
            f"print([main(['audit', *args]) for args, _ in {[c for c in cases]!r}])\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    probe = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    *listed, codes, heavy = probe.stdout.strip().splitlines()
    assert codes == str([c for _, c in cases]) and heavy == "[]", probe.stdout + probe.stderr
    errors = probe.stderr.strip().splitlines()
    assert len(errors) == 4 and "Traceback" not in probe.stderr, probe.stderr
    assert "ex1.modes_controlable, ex1.nope; nearest: ex1.modes_controllable" in errors[0]
    assert "--readme needs the full audit" in errors[1] and "is a directory" in errors[2] and "missing.md" in errors[3]
    assert tuple(listed) == audit.claim_ids()


def test_light_claim_ids_are_the_registry():
    """The ids `paper-repro audit --list` reads from the claim modules' source (no import) are the
    registry's, in its order; a claim the scan would miss (registered by a decorator it does not know)
    or count twice is caught by the comparison."""
    from paper_repro.paper import claim_ids

    assert claim_ids.scan() == audit.claim_ids()
    assert set(claim_ids.DECORATORS) == {"claim", "example_claim", "proof_claim"}
    assert claim_ids.order(["paper.a", "ex2.b", "ex1.c", "ex2.a", "ex1.d"]) == ["ex1.c", "ex1.d", "ex2.b", "ex2.a",
                                                                                 "paper.a"]


def test_sim_rounding():
    assert audit.sim(1.2345678) == 1.23457 and audit.sim(None) is None and math.isinf(audit.sim(math.inf))


# --- coverage of the paper: one entry per label of the source ------------------------------------
SOURCE = ROOT / "paper_repro" / "paper" / "data" / published.SOURCE_NAME


def test_root_causes_are_shared_and_explained(fresh):
    used = {r for c in fresh["claims"] for r in c.get("root_causes", ())}
    assert used == set(fresh["root_causes"]) and all(isinstance(s, str) and s for s in fresh["root_causes"].values())
    # a root cause explains several claims where they share it (the printed G0/Gd: ten claims)
    assert sum(c.get("root_cause") == "printed_G0_Gd" for c in fresh["claims"]) >= 10


def test_audit_md_opens_with_the_ranked_summary(audit_report):
    from paper_repro.paper.audit import render

    text = render.render_markdown(audit_report)
    summary = text.index("## Referee's summary")
    assert summary < text.index("## Claims") < text.index("### `")
    ranked = audit_report.root_causes()
    positions = [text.index(f"`{r}`:", summary) for r in ranked]
    assert positions == sorted(positions)
    order = ("substantive", "consequential", "minor")
    severities = [ROOT_CAUSES[r].severity for r in ranked]
    assert severities == sorted(severities, key=order.index)
    # every claim's severity is the most serious of its root causes'
    for c in audit_report.claims:
        if c.root_causes:
            assert c.severity == min((ROOT_CAUSES[r].severity for r in c.root_causes), key=order.index), c.id
    committed = (ROOT / "AUDIT.md").read_text()
    part = slice(text.index("## Referee's summary"), text.index("## Claims"))
    assert committed[committed.index("## Referee's summary"):committed.index("## Claims")] == text[part], \
        "stale AUDIT.md summary: run `make audit`"


def test_counts_per_kind_and_root_cause(fresh):
    """The counts of audit.json, recomputed here from the claims: per kind and verdict; the headline
    (paper claims only, their root causes each counted once); per root cause (its claims, by kind)."""
    claims, counts = fresh["claims"], fresh["counts"]
    kinds = ("paper", "diagnostic", "corrected", "package")
    for kind in kinds:
        for verdict in audit.VERDICTS:
            assert counts["by_kind"][kind][verdict] == sum(c["kind"] == kind and c["verdict"] == verdict
                                                           for c in claims), (kind, verdict)
    assert sum(sum(v.values()) for v in counts["by_kind"].values()) == len(claims)
    paper = [c for c in claims if c["kind"] == "paper"]
    head = counts["headline"]
    assert head["claims"] == len(paper) and all(head[v] == sum(c["verdict"] == v for c in paper) for v in audit.VERDICTS)
    causes = {r for c in paper for r in c.get("root_causes", ())}
    assert head["root_causes"] == len(causes) == sum(head["by_severity"].values())
    for s, n in head["by_severity"].items():
        assert n == sum(ROOT_CAUSES[r].severity == s for r in causes), s
    assert set(counts["by_root_cause"]) == set(fresh["root_causes"])
    for r, entry in counts["by_root_cause"].items():
        listed = [c for c in claims if r in c.get("root_causes", ())]
        assert entry["claims"] == [c["id"] for c in listed] and entry["severity"] == ROOT_CAUSES[r].severity, r
        assert entry["by_kind"] == {k: n for k in kinds if (n := sum(c["kind"] == k for c in listed))}, r


def test_kinds_follow_what_the_claims_are(fresh):
    """The corrected examples' claims (and only they) are 'corrected', the package's own designs
    'package', the explanations of the printed G0 and Gd 'diagnostic'."""
    kind = {c["id"]: c["kind"] for c in fresh["claims"]}
    assert all((kind[i] == "corrected") == (".corrected_" in i) for i in kind)
    assert all(kind[f"ex{k}.{n}"] == "package" for k in (1, 2) for n in ("rederived_design", "closed_loop_rederived"))
    assert all(kind[f"ex{k}.published_{m}_explained"] == "diagnostic" for k in (1, 2) for m in ("G0", "Gd"))
    assert sum(v == "paper" for v in kind.values()) > len(kind) / 2


def test_kind_and_root_cause_are_checked_when_registered():
    from paper_repro.paper.audit import findings

    with pytest.raises(ValueError, match="kind"):
        findings.check_kind("paper.x", "guess")
    with pytest.raises(ValueError, match="corrected"):
        findings.check_kind("ex1.corrected_x", "paper")
    with pytest.raises(ValueError, match="no_such_cause"):
        findings.check_root_causes("paper.x", ("no_common_G0", "no_such_cause"))


def test_coverage_has_every_label_of_the_source(fresh):
    """Parsed here independently of the audit: a label missing from the coverage fails."""
    labels = re.findall(r"\\label\{([^}]+)\}", SOURCE.read_text())
    assert len(labels) == 52
    assert [e["label"] for e in fresh["coverage"]] == labels
    ids = set(audit.claim_ids())
    for e in fresh["coverage"]:
        assert set(e) >= {"label", "claims", "note"} and e["note"], e
        assert set(e["claims"]) <= ids, e


def test_every_theorem_lemma_and_corollary_has_claims(fresh):
    """The statement labels are found here from the environments (the label a theorem, lemma or
    corollary carries before any nested environment)."""
    statements = []
    for m in re.finditer(r"\\begin\{(theorem|lemma|corollary)\}(.*?)\\end\{\1\}", SOURCE.read_text(), flags=re.S):
        head = m.group(2).split("\\begin{")[0]
        statements += re.findall(r"\\label\{([^}]+)\}", head)[:1]
    assert len(statements) == 12, statements
    empty = [e["label"] for e in fresh["coverage"] if e["kind"] in ("theorem", "lemma", "corollary") and not e["claims"]]
    assert not empty, empty
    kinds = {e["label"]: e["kind"] for e in fresh["coverage"]}
    assert all(kinds[s] in ("theorem", "lemma", "corollary") for s in statements), statements


def test_coverage_rejects_an_unknown_label():
    from paper_repro.paper.audit import coverage
    from paper_repro.errors import AuditError

    with pytest.raises(AuditError, match="eq:no_such_label"):
        coverage.coverage({"x": ("eq:no_such_label",)})


# --- simulation-based claims: evaluated over a declared family of signals --------------------------
SIMULATION_CLAIMS = ("ex1.closed_loop_published", "ex1.closed_loop_rederived", "ex1.settling_time_bound",
                     "ex2.closed_loop_published", "ex2.closed_loop_rederived", "ex2.settling_time_bound",
                     "paper.thm1_conclusions", "paper.switched_homogeneous_scaling", "paper.thm3_min_dwell_local_fts",
                     "paper.thm3_fixed_time_attractive", "paper.conclusions_global_dwell", "paper.sddt_convergence",
                     "paper.mdt2_disturbed")


def test_simulation_claims_have_six_signals_and_follow_the_rule(fresh):
    from paper_repro.paper.audit import examples_closed_loop, sec4_simulations

    claims = {c["id"]: c for c in fresh["claims"]}
    with_signals = {i for i, c in claims.items() if "per_signal" in c["evidence"]}
    assert set(SIMULATION_CLAIMS) <= with_signals, set(SIMULATION_CLAIMS) - with_signals
    for i in with_signals:
        per = claims[i]["evidence"]["per_signal"]
        # the corrected claims take the signal classes of their theorem (paper_repro.audit.corrected),
        # not the declared family
        assert ".corrected_" in i or len({p["signal"] for p in per}) >= 6, i
        words = [p["verdict"] for p in per]
        assert set(words) <= set(audit.VERDICTS), i
        rule = {"common": examples_closed_loop.common_verdict,
                "for_every_signal": sec4_simulations.for_every_signal}[claims[i]["evidence"]["signal_rule"]]
        assert claims[i]["verdict"] == rule(words), i


def test_signal_family_spans_two_decades():
    from paper_repro.paper import scenarios

    family = scenarios.signal_family(2)
    periods = [s.min_dwell for s in family if s.name.startswith("periodic")]
    assert len(family) >= 6 and len(periods) >= 3 and max(periods) / min(periods) >= 100
    assert sum(s.min_dwell == float("inf") for s in family) == 2  # each mode alone
    assert any(s.name.startswith("random") for s in family)


@pytest.mark.parametrize("words, common, universal", [
    (["holds", "holds"], "holds", "holds"), (["fails", "fails"], "fails", "fails"),
    (["holds", "fails"], "ambiguous", "fails"), (["holds", "not-checkable"], "ambiguous", "ambiguous"),
    (["not-checkable"], "not-checkable", "not-checkable")])
def test_signal_rules(words, common, universal):
    from paper_repro.paper.audit import examples_closed_loop, sec4_simulations

    assert examples_closed_loop.common_verdict(words) == common
    assert sec4_simulations.for_every_signal(words) == universal


# --- errata: one entry per failing formula claim --------------------------------------------------
def test_errata_cover_every_failing_formula_claim(audit_report):
    from paper_repro.paper.audit import errata

    items = errata.errata(audit_report)
    with_formula = {c.id for c in audit_report.claims if c.verdict == "fails" and errata._latex_items(c.evidence)}
    assert {e.claim_id for e in items} == with_formula and len(items) >= 12
    for e in items:
        assert e.printed != e.corrected and "\\" in e.corrected
    tex = errata.render_latex(items)
    assert tex.count("\\item[") == len(items) and tex.count("\\[") == 2 * len(items)


# --- the findings as calibrated: severities, attributions, folds -----------------------------------
def _claims(fresh) -> dict:
    return {c["id"]: c for c in fresh["claims"]}


def test_adt_counterexample_and_the_standard_average_dwell_time(fresh):
    """At mu = 0 the printed eq:ADT admits the 1 ms signal under which the verified design grows; with
    the standard gamma (V_j <= gamma V_i) and tau_d > ln(gamma)/rho, every tested periodic signal is
    stable, and shorter dwells can grow (the bound matters): the finding is consequential."""
    ev = _claims(fresh)["paper.adt_gamma_at_mu_zero"]["evidence"]
    assert ev["lmi_eq_MLF_LMI_at_rho"]["holds"] and all(ev["each_mode_hurwitz"])
    assert all(abs(e[0] + 1.5) < 1e-9 and abs(abs(e[1]) - 1) < 1e-9 for eig in ev["closed_loop_eigenvalues"] for e in eig)
    assert ev["period_map_spectral_radius"] > 1 + 1e-9 and ev["tau_d_of_signal"] > ev["tau_d_required_printed"]
    std = ev["standard_reading"]
    assert std["gamma_least"] > 1 and abs(std["tau_d_required"] - math.log(std["gamma_least"])) < 1e-4
    assert std["stable_at_every_dwell_above_tau_d"] and all(r < 1 for r in std["period_map_spectral_radius_at_dwell"].values())
    assert any(r > 1 for r in std["period_map_spectral_radius_below_tau_d"].values())
    assert ROOT_CAUSES["adt_gamma_mu0"].severity == "consequential"


def test_calibrated_severities():
    """The referee's calibration: the eq:u typo is one minor finding, apart from thm:disturbances' mu = 0
    bound (consequential); two P_i printed for eq:u a labelling mismatch; Theorem 1 stands although a
    sentence of its proof fails."""
    expected = {"euclidean_for_homogeneous_norm": "minor", "thm_disturbances_exp_constant": "consequential",
                "printed_law_label": "minor", "lmi_feasibility_claim": "consequential",
                "adt_gamma_mu0": "consequential", "printed_design_lmi": "substantive"}
    assert {r: ROOT_CAUSES[r].severity for r in expected} == expected


def test_folded_root_causes_keep_their_ids(fresh):
    from paper_repro.paper.audit.findings import FOLDED

    assert fresh["folded_root_causes"] == {r: list(into) for r, into in FOLDED.items()}
    for old, into in FOLDED.items():
        assert old not in ROOT_CAUSES and set(into) <= set(ROOT_CAUSES), old
    claims = _claims(fresh)
    c = claims["ex2.closed_loop_published"]
    assert c["root_causes"] == ["printed_design_lmi", "nonvanishing_disturbance"]
    failures = c["evidence"]["failures"]
    assert failures["every_failing_pair_explained"] and failures["undisturbed_fails (printed_design_lmi)"] > 0
    assert failures["disturbed_fails (nonvanishing_disturbance)"] > 0
    assert not any("unpublished_signal" in x.get("root_causes", ()) or "printed_closed_loop" in x.get("root_causes", ())
                   for x in fresh["claims"])


def test_example1_settling_miss_is_the_printed_lmis(fresh):
    """Under mode 1 alone (no switching) the printed Example 1 misses eq:finite_time_stability at the
    stated rho and meets it at the largest rho its gains certify in mode 1 (< the stated rho)."""
    c = _claims(fresh)["ex1.settling_time_bound"]
    assert c["verdict"] == "fails" and c["root_cause"] == "printed_design_lmi"
    assert c["evidence"]["signal_rule"] == "for_every_signal"
    mode1 = next(p for p in c["evidence"]["per_signal"] if p["signal"] == "mode 1 only")
    run = mode1["readings"]["K0_zero"]
    assert run["verdict"] == "fails" and run["t_end"] > run["bound_to_zero"]
    cert = run["at_largest_certified_rho"]
    assert cert["verdict"] == "holds" and cert["rho"] < 2 and run["t_end"] <= cert["bound_to_zero"]
    att = c["evidence"]["attribution"]
    assert att["explained_by_the_certified_rho"] and "mode 1 only" in att["signals_within_the_bound_at_the_certified_rho"]


# --- the findings the review found missing, each a claim with computed evidence --------------------
def test_missing_findings_are_claims_with_evidence(fresh):
    claims = _claims(fresh)
    verdicts = {i: c["verdict"] for i, c in claims.items()}
    assert {i: verdicts[i] for i in ("paper.dis_con_uncertainty", "ex1.origin_held_under_disturbance",
                                     "ex2.origin_held_under_disturbance", "ex2.K0_printed", "ex2.regime_named",
                                     "paper.thm_disturbances_mu_range", "paper.law_continuous_at_mu_minus_one",
                                     "paper.conclusions_global_dwell")} == dict.fromkeys(
        ("paper.dis_con_uncertainty", "ex1.origin_held_under_disturbance", "ex2.origin_held_under_disturbance",
         "ex2.K0_printed", "ex2.regime_named", "paper.thm_disturbances_mu_range",
         "paper.law_continuous_at_mu_minus_one", "paper.conclusions_global_dwell"), "fails")
    assert verdicts["ex1.K0_printed"] == verdicts["ex1.regime_named"] == "holds"
    # the uncertainty: the ratio over ||x||_d^mu scales as e^{-mu s} along d(s) z, bounded only at mu = 0
    unc = claims["paper.dis_con_uncertainty"]["evidence"]
    assert unc["mu=0"]["bounded_over_R"] and not unc["mu=0.5"]["bounded_over_R"]
    assert all(abs(unc[f"mu={m:g}"]["log_slope_in_s"] + m) < 1e-6 for m in (-0.5, 0.5))
    # the printed Gd gives mode 2 the degree -mu (+1/10 in Example 1, -1 in Example 2)
    for k, degree in ((1, "1/10"), (2, "-1")):
        ev = claims[f"ex{k}.published_Gd_mode2_degree"]
        assert ev["verdict"] == "holds" and ev["kind"] == "diagnostic"
        assert ev["evidence"]["mode2"]["degrees_with_some_K0"] == [degree] and ev["evidence"]["commutator_equals_minus_mu_A0"]
    # Example 2 needs K0 != 0 in some mode; the law at mu = -1 jumps across x = 0, at mu = -1/2 it does not
    assert not all(claims["ex2.K0_printed"]["evidence"][f"mode{i}"]["K0_zero_possible"] for i in (1, 2))
    jumps = claims["paper.law_continuous_at_mu_minus_one"]["evidence"]
    assert min(jumps["mu=-1"]["jump_of_u_across_0"].values()) >= 0.5 * jumps["mu=-1"]["twice_K_pi_z"]
    # the disturbance argument's premises: u decreases to 0 near x = 0 and E omega(t) != 0 but at isolated times
    for k in (1, 2):
        ev = claims[f"ex{k}.origin_held_under_disturbance"]["evidence"]
        readings = [v for v in ev.values() if isinstance(v, dict)]
        assert readings and all(r["u_decreases_to_0"] and r["E_omega_nonzero_except_isolated_times"] for r in readings)
    # the Conclusions: for both signs a run with every dwell >= 1 s ends larger than it started
    per = claims["paper.conclusions_global_dwell"]["evidence"]["per_signal"]
    for sign in ("mu = -0.5", "mu = 0.5"):
        grown = [p for p in per if p["signal"].startswith(sign) and p["verdict"] == "fails"]
        assert grown and all(p["min_V_last_20pct_over_V0"] > 1 for p in grown), sign


def test_theorems_at_the_strength_they_state(fresh):
    claims = _claims(fresh)
    # cor:sddt: both conclusions; for mu > 0 the time to a level, scaled by eps^mu, stays bounded
    per = claims["paper.sddt_convergence"]["evidence"]["per_signal"]
    assert claims["paper.sddt_convergence"]["verdict"] == "holds"
    positive = [p for p in per if p["signal"].startswith("mu = 0.5")]
    assert len(positive) == 8 and all(p["q_growth"] <= 2.0 and None not in p["time_to_level"].values() for p in positive)
    # thm:2020: degrees beyond Theorem 1's admissible interval (mu < 1 for the double integrator) included
    any_degree = claims["paper.thm2020_any_degree"]
    assert any_degree["verdict"] == "holds" and {"mu=2", "mu=4", "mu=-2"} <= set(any_degree["evidence"])
    assert all(v["rate_delta_over_eta"] > 0 for k, v in any_degree["evidence"].items() if k.startswith("mu="))
    cond = claims["paper.thm2020_L_condition"]["evidence"]
    assert not cond["L_symmetric"] and cond["a_symmetric_part"]["lambda_max_at_min_norm_G0"] > 0
    assert cond["a_symmetric_part"]["min_over_family"] < 0 and cond["b_hurwitz"]["met_by_every_L"]
    # eq:MDT2: the disturbed runs, both signs, with the decay at eta on every segment
    mdt2 = claims["paper.mdt2_disturbed"]
    assert mdt2["verdict"] == "holds"
    rows = mdt2["evidence"]["per_signal"]
    assert {p["signal"].split(":")[0] for p in rows} == {"mu = -0.5", "mu = 0.5"}
    assert all(p["decay_eq_ILF_Dynamics"]["holds_on_every_segment"] for p in rows)
    for m in (-0.5, 0.5):  # kappa used = 2 x the sampled supremum, and eta = rho - kappa > 0
        ev = mdt2["evidence"][f"mu={m:g}"]
        assert math.isclose(ev["kappa_used"], 2 * ev["kappa_sampled"], rel_tol=1e-5) and ev["rate"] > 0


def test_audit_md_leaves_every_runs_numbers_to_the_json(fresh):
    """AUDIT.md shows each signal's verdict of a simulation-based claim and says where the rest is."""
    text = (ROOT / "AUDIT.md").read_text()
    assert '"readings"' not in text and "n_steps" not in text
    for c in fresh["claims"]:
        if "per_signal" in c["evidence"]:
            n = len(c["evidence"]["per_signal"])
            assert f"`per_signal` ({n}; in full in `figures/audit.json`, evidence.per_signal of this claim)" in text, c["id"]
