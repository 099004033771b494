"""Every input handled, every run honest about how it ended (issue: inputs). Each class is driven
through the CLI (in process: ``main([...])`` with capsys; a handful in subprocesses under a memory
limit) and through the API: exit code, a one-line message on stderr, no traceback, no
RuntimeWarning, no ``nan`` in a message. The speed of the fast answers is measured in
benchmarks/bench_cli.py, not here."""

from __future__ import annotations

import json
import os
import re
import resource
import subprocess
import sys
import warnings
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import control
import numpy as np
import pytest

import paper_repro
from paper_repro import validation
from paper_repro.cli import main
from paper_repro.design import Design, design
from paper_repro.errors import DesignVerificationError, ModelError, MuNotAdmissibleError
from paper_repro.model import SwitchedLinearSystem
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching, parse_switching_spec
from paper_repro.simulate import simulate

CHAIN = """name = "chain"
[[modes]]
A = [[0, 1], [0, 0]]
B = [[0], [1]]
"""

TWO_CHAINS = """name = "two chains"
[[modes]]
A = [[0, 1, 0], [0, 0, 2], [0, 0, 0]]
B = [[0], [0], [1]]
[[modes]]
A = [[0, 2, 0], [0, 0, 1], [0, 0, 0]]
B = [[0], [0], ["1/2"]]
"""

#: Mode 2's unreachable part is a Jordan block of eigenvalue 2 (size 3, in a non-triangular basis):
#: the exact Kalman decomposition reports it as 2, 2, 2 (numpy's eigvals of the block: 1.99999, 2.00000+-7e-6j).
UNCONTROLLABLE_DEFECTIVE = """[[modes]]
A = [[0, 1, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [0, 0, 0, 0, 1], [0, 0, 0, 0, 0]]
B = [[0], [0], [0], [0], [1]]
[[modes]]
A = [["5/3", "5/3", "1/3", 0, 0], ["-1/3", "8/3", "1/3", 0, 0], ["1/3", "1/3", "5/3", 0, 0], [1, 0, 0, 0, 1], [0, 0, 0, 0, 0]]
B = [[0], [0], [0], [0], [1]]
"""

MEMORY_LIMIT = 2 * 2**30  # bytes of address space for the subprocesses: far below what a runaway input would take


def write(tmp_path: Path, text: str, name: str = "sys.toml") -> str:
    f = tmp_path / name
    f.write_text(text)
    return str(f)


def cli(argv, capsys):
    """Run the CLI in process; fail on any RuntimeWarning; return (code, out, err)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    # no computed nan: the user's own input, echoed in quotes, is the only place it may appear
    assert "Traceback" not in err and not re.search(r"\bnan\b", re.sub(r"'[^']*'", "", err), re.I), err
    return lines[0]


@pytest.fixture(scope="module")
def designs(tmp_path_factory):
    """A common (Theorem 1) and a multiple-Lyapunov (Theorem 3) design of the two chains, as files."""
    d = tmp_path_factory.mktemp("designs")
    system = SwitchedLinearSystem.from_toml(write(d, TWO_CHAINS))
    common = design(system, mu=-0.5, rho=1.0)
    multiple = design(system, mu=-0.5, rho=1.0, lyapunov="multiple")
    common.save(d / "common.json")
    multiple.save(d / "multiple.json")
    return {"dir": d, "common": str(d / "common.json"), "multiple": str(d / "multiple.json"),
            "system": system, "common_design": common, "multiple_design": multiple}


# --- 1. numbers at the boundary -------------------------------------------------------------------
@pytest.mark.parametrize("entry, match", [
    ('"nan"', "non-finite"), ("inf", "non-finite"), ('"1/0"', "cannot read"), ('"1+2j"', "cannot read"),
    ("1e300", "magnitude"), ("1e-300", "magnitude"), ('"1e999999999"', "beyond float64"), ("true", "boolean"),
    ('"abc"', "cannot read"), ("[1]", "not a real number"), ('"1e500/3"', r"\(numerator\).*beyond float64"),
    ('"0.1/1e-500"', r"\(denominator\).*beyond float64"),
])
def test_system_file_entries_exit_2(tmp_path, capsys, entry, match):
    text = CHAIN.replace("A = [[0, 1], [0, 0]]", f"A = [[0, {entry}], [0, 0]]")
    code, out, err = cli(["design", write(tmp_path, text), "--mu", "-0.5", "--rho", "1"], capsys)
    line = one_line_error(err)
    assert code == 2 and "mode 1, A[1,2]" in line and re.search(match, line), line
    assert "sys.toml" in line  # the file is named


@pytest.mark.parametrize("option, value, match", [
    ("--mu", "nan", "--mu: non-finite"), ("--mu", "x", "--mu: cannot read"), ("--rho", "inf", "--rho: non-finite"),
    ("--rho", "0", "--rho must be > 0"), ("--cond-bound", "0.5", "--cond-bound must be >= 1"),
    ("--gain-slack", "nan", "--gain-slack: non-finite"), ("--rho", "1e400", "--rho: non-finite|magnitude"),
])
def test_design_options_exit_2_with_the_option_name(tmp_path, capsys, option, value, match):
    options = {"--mu": "-0.5", "--rho": "1"} | {option: value}
    args = ["design", write(tmp_path, CHAIN)] + [v for kv in options.items() for v in kv]
    code, out, err = cli(args, capsys)
    assert code == 2 and re.search(match, one_line_error(err)), err


@pytest.mark.parametrize("value", [np.float64(-0.5), np.float32(-0.5), Fraction(-1, 2), Decimal("-0.5"), "-1/2", -0.5])
def test_design_accepts_every_real_number_type(value):
    system = SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]])])
    d = design(system, mu=value, rho=np.int64(1), certify=False)
    assert d.mu == -0.5 and d.verified


@pytest.mark.parametrize("value, name", [(None, "mu"), ("fast", "mu"), (True, "mu"), (1 + 1j, "mu")])
def test_design_rejects_non_numbers_naming_the_argument(value, name):
    system = SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]])])
    with pytest.raises(ModelError, match=rf"^{name}\b"):
        design(system, mu=value, rho=1)
    with pytest.raises(ModelError, match=r"^rho\b"):
        design(system, mu=-0.5, rho="slow")


def test_validation_rules_are_the_same_for_every_consumer():
    """bool and complex arrays are refused by the plant, the LMI checks and the homogeneous norm alike;
    an object array of Fractions is accepted by each."""
    from paper_repro.hnorm import HomogeneousNorm
    from paper_repro.verification import checked_matrix

    bad = [np.array([[True, False], [False, True]]), np.eye(2) * (1 + 0j)]
    for M in bad:
        for consume in (lambda M: SwitchedLinearSystem.from_arrays(modes=[(M, [[0], [1]])]),
                        lambda M: checked_matrix(M, "A"), lambda M: HomogeneousNorm(Gd=M, P=np.eye(2))):
            with pytest.raises(ModelError):
                consume(M)
    exact = np.array([[Fraction(1), Fraction(0)], [Fraction(0), Fraction(1)]], dtype=object)
    assert checked_matrix(exact, "A").dtype == float
    assert HomogeneousNorm(Gd=exact, P=np.eye(2))(np.array([1.0, 0.0])) == pytest.approx(1.0)


def test_design_file_with_nan_or_a_string_matrix_exit_2(tmp_path, capsys, designs):
    data = json.loads(Path(designs["common"]).read_text())
    text = json.dumps(data).replace(str(data["modes"][0]["K"][0][0]), "NaN", 1)
    code, out, err = cli(["simulate", write(tmp_path, text, "d.json"), "--x0", "1,0,0", "--t-final", "1"], capsys)
    assert code == 2 and "not valid JSON" in one_line_error(err)
    data["modes"][0]["P"] = "identity"
    code, out, err = cli(["simulate", write(tmp_path, json.dumps(data), "d.json"), "--x0", "1,0,0", "--t-final", "1"],
                         capsys)
    assert code == 2 and "modes[1].P" in one_line_error(err)


@pytest.mark.parametrize("args, match", [
    (["--x0", "1,nan,0"], "--x0 entry 2: non-finite"), (["--x0", "1,0,1e20"], "--x0 entry 3: magnitude"),
    (["--t-final", "-1"], "--t-final must be > 0"), (["--rtol", "1e-20"], "--rtol must be in"),
    (["--atol", "0"], "--atol must be in"), (["--switching", "periodic:nan"], "non-finite"),
])
def test_simulate_options_exit_2(capsys, designs, args, match):
    base = {"--x0": "1,0,0", "--t-final": "1"}
    extra = dict(zip(args[::2], args[1::2]))
    argv = ["simulate", designs["common"]] + [v for k, x in (base | extra).items() for v in (k, x)]
    code, out, err = cli(argv, capsys)
    assert code == 2 and re.search(match, one_line_error(err)), err


# --- bugs of the issue ----------------------------------------------------------------------------
def test_x0_zero_is_a_valid_start(tmp_path, capsys, designs):
    out_csv = tmp_path / "zero.csv"
    code, out, err = cli(["simulate", designs["common"], "--x0", "0,0,0", "--t-final", "1", "--out", out_csv], capsys)
    assert code == 0, err
    rows = out_csv.read_text().strip().splitlines()
    assert len(rows) == 2 and "settled at: 0.0" in out  # header and one row


@pytest.mark.parametrize("command", ["design", "simulate"])
@pytest.mark.parametrize("where", ["missing/dir/out", "."])
def test_unwritable_output_exit_2_before_computing(tmp_path, capsys, designs, command, where):
    target = str(tmp_path / where) if where != "." else str(tmp_path)
    argv = (["design", write(tmp_path, CHAIN), "--mu", "-0.5", "--rho", "1", "--json", target] if command == "design"
            else ["simulate", designs["common"], "--x0", "1,0,0", "--t-final", "1", "--out", target])
    code, out, err = cli(argv, capsys)
    line = one_line_error(err)
    assert code == 2 and target in line and out == ""  # nothing computed


def test_cli_defaults_are_the_librarys_and_the_tiny_x0_is_within_its_bound(capsys, designs):
    """The false 'EXCEEDS the bound' of a small x0 came from the CLI's own atol 1e-10."""
    from paper_repro.tolerances import SIMULATE_RTOL

    code, out, err = cli(["simulate", designs["common"], "--x0", "1e-6,0,0", "--t-final", "1"], capsys)
    assert code == 0, err
    assert f"rtol {SIMULATE_RTOL:g}" in out and "(automatic, largest)" in out
    assert "within the bound" in out and "EXCEEDS" not in out and "relative for the integration tolerance" in out


def test_mu_below_minus_one_exit_3(tmp_path, capsys):
    code, out, err = cli(["design", write(tmp_path, CHAIN), "--mu", "-1.5", "--rho", "1"], capsys)
    line = one_line_error(err)
    assert code == 3 and "mu >= -1" in line
    with pytest.raises(MuNotAdmissibleError, match="mu >= -1"):
        design(SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]])]), mu=-1.5, rho=1)


@pytest.mark.parametrize("name", ['quote " inside', "back\\slash", "new\nline", "tab\tand 'single'"])
def test_to_toml_round_trips_any_name(tmp_path, name):
    s = SwitchedLinearSystem.from_arrays(modes=[([[0, "1/3"], [0, 0]], [[0], [1]], [[1], [0]])], name=name)
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    back = SwitchedLinearSystem.from_toml(path)
    assert back.name == name and back.modes[0].A_exact == s.modes[0].A_exact and back.modes[0].E[0, 0] == 1


def test_not_certified_always_says_why(monkeypatch, tmp_path, capsys):
    """A certificate that fails (forced: every exact definiteness test made to fail) is printed with
    its reason: which statement, which mode, the LDL^T pivots."""
    from paper_repro import certificate

    real = certificate.exact_definiteness

    def fail(M):
        return certificate.Definiteness(psd=False, pd=False, pivots=real(M).pivots)
    monkeypatch.setattr(certificate, "exact_definiteness", fail)
    code, out, err = cli(["design", write(tmp_path, CHAIN), "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 0, err
    line = next(l for l in out.splitlines() if "exact certificate" in l)
    assert re.search(r"not certified: mode1\.P \(P > 0\): \d+ LDL\^T pivots computed, smallest [0-9.e+-]+", line), line


def test_design_prints_the_smallest_margin_of_each_lmi(tmp_path, capsys):
    code, out, err = cli(["design", write(tmp_path, TWO_CHAINS), "--mu", "-0.5", "--rho", "1"], capsys)
    line = next(l for l in out.splitlines() if "LMI margins" in l)
    margins = dict(re.findall(r"(mode\d\.(?:lmi|PGd|P)) ([0-9.e+-]+)", line))
    assert set(margins) == {f"mode{i}.{k}" for i in (1, 2) for k in ("lmi", "PGd", "P")}
    assert all(float(v) > 0 for v in margins.values())


# --- 2. runs that end badly -----------------------------------------------------------------------
def test_a_capped_run_exits_4_and_still_writes(tmp_path, capsys, designs, monkeypatch):
    module = sys.modules["paper_repro.simulate"]
    real = module.simulate
    monkeypatch.setattr(module, "simulate", lambda **kw: real(max_steps=20, **kw))  # the CLI looks it up at run time
    out_csv = tmp_path / "cut.csv"
    code, out, err = cli(["simulate", designs["common"], "--x0", "1,0,0", "--t-final", "4", "--out", out_csv], capsys)
    line = one_line_error(err)
    assert code == 4 and "did not complete" in line and "max_steps" in out and str(out_csv) in line
    assert "holds" not in out and "within the bound" not in out and "bounds not checked" in out
    assert "summary: run DID NOT COMPLETE (max_steps)" in out
    assert len(out_csv.read_text().splitlines()) > 2


def test_a_diverging_run_stops_with_its_reason_no_warning():
    """An unstable loop (u = 0 on x' = x) stops as diverged, without RuntimeWarning, and says so."""
    class Zero:
        def __call__(self, x, sigma):
            return np.zeros(1) if np.ndim(x) == 1 else np.zeros((len(x), 1))

        def lyapunov(self, x, sigma):
            return float(np.linalg.norm(x)) if np.ndim(x) == 1 else np.linalg.norm(x, axis=1)

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = simulate([([[1.0]], [[1.0]])], Zero(), x0=[1.0], t_final=100.0)
    assert res.stop_reason == "diverged" and not res.completed and "diverges" in res.message
    assert np.all(np.isfinite(res.x)) and res.t[-1] < 100.0


# --- 3. bounded time and memory -------------------------------------------------------------------
@pytest.mark.parametrize("spec, t_final, match", [
    ("periodic:1e-9", "1e6", "needs up to"), ("random:1e-9:1", "1000", "needs up to"), ("periodic:1e-6", "1", "needs up to"),
])
def test_huge_switching_is_refused_with_the_number(capsys, designs, spec, t_final, match):
    code, out, err = cli(["simulate", designs["common"], "--x0", "1,0,0", "--t-final", t_final, "--switching", spec],
                         capsys)
    line = one_line_error(err)
    assert code == 2 and re.search(match + r" [0-9.e+]+ segments", line), line


def test_schedules_refuse_more_segments_than_supported():
    with pytest.raises(ModelError, match="needs 1e\\+12 segments"):
        PeriodicSwitching(period=1e-6, n_modes=2).schedule(1e6)
    with pytest.raises(ModelError, match="segments"):
        RandomDwellSwitching(min_dwell=1e-9, n_modes=2, seed=0).schedule(1.0)


def test_oversized_inputs_are_refused_up_front(tmp_path, capsys):
    n = validation.MAX_STATES + 1
    big = "\n".join(["[[modes]]", "A = " + str([[0] * n for _ in range(n)]), "B = " + str([[0]] * n)])
    code, out, err = cli(["design", write(tmp_path, big), "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 2 and f"n = {n} states; at most {validation.MAX_STATES}" in one_line_error(err)
    many = "\n".join(["[[modes]]\nA = [[0]]\nB = [[1]]"] * (validation.MAX_MODES + 1))
    code, out, err = cli(["design", write(tmp_path, many), "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 2 and f"at most {validation.MAX_MODES} are supported" in one_line_error(err)
    (tmp_path / "huge.toml").write_bytes(b"#" * (validation.MAX_FILE_BYTES + 1))
    code, out, err = cli(["design", tmp_path / "huge.toml", "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 2 and "at most" in one_line_error(err)


# --- 4. design files re-verified on load ----------------------------------------------------------
@pytest.mark.parametrize("edit, first", [
    (lambda d: d["modes"][0]["K"][0].__setitem__(0, d["modes"][0]["K"][0][0] + 50), "mode1.lmi"),
    (lambda d: d["modes"][1]["A0"][0].__setitem__(1, 7.0), "A0_def_mode2"),
    (lambda d: d.__setitem__("Gd", [[2.0 if i == j else 0.0 for j in range(3)] for i in range(3)]), "Gd_def_mode1"),
    (lambda d: d["modes"][1]["P"][0].__setitem__(0, d["modes"][1]["P"][0][0] * 2), "common_P"),
])
def test_edited_design_files_exit_3_naming_the_first_failing_check(tmp_path, capsys, designs, edit, first):
    data = json.loads(Path(designs["common"]).read_text())
    edit(data)
    path = write(tmp_path, json.dumps(data), "edited.json")
    code, out, err = cli(["simulate", path, "--x0", "1,0,0", "--t-final", "0.5"], capsys)
    line = one_line_error(err)
    assert code == 3 and f"re-verification: {first} =" in line and "--no-verify" in line, line
    code, out, err = cli(["simulate", path, "--x0", "1,0,0", "--t-final", "0.5", "--no-verify"], capsys)
    assert code in (0, 4) and out.count("UNVERIFIED DESIGN") >= 3 and "summary: UNVERIFIED DESIGN" in out


def test_edited_check_flag_or_dwell_time_does_not_pass(tmp_path, designs):
    data = json.loads(Path(designs["multiple"]).read_text())
    data["checks"]["mode1.lmi"]["holds"] = False  # a flag edited: recomputed, so harmless
    assert Design.from_json(data, source="flag").verified
    data["dwell_time"]["gamma"] = 1.0000001  # the requirement made easier by hand
    with pytest.raises(DesignVerificationError, match="dwell_time.gamma"):
        Design.from_json(data, source="edited")
    data["lyapunov"] = "several"
    with pytest.raises(ModelError, match="lyapunov must be one of 'common', 'multiple'"):
        Design.from_json(data, source="edited")


@pytest.mark.parametrize("schema, match", [("paper-repro/design/2", "'paper-repro/design/2' found.*reads "
                                            "'paper-repro/design/1'"), ("other/1", "not a design file")])
def test_schema_versions_are_named(tmp_path, capsys, designs, schema, match):
    data = json.loads(Path(designs["common"]).read_text()) | {"schema": schema}
    code, out, err = cli(["simulate", write(tmp_path, json.dumps(data), "v.json"), "--x0", "1,0,0", "--t-final", "1"],
                         capsys)
    assert code == 2 and re.search(match, one_line_error(err))


# --- dwell times of multiple-Lyapunov designs (issue 11, section 4) -------------------------------
def test_design_reports_gamma_and_dwell_times_and_writes_them(tmp_path, capsys):
    out_json = tmp_path / "m.json"
    code, out, err = cli(["design", write(tmp_path, TWO_CHAINS), "--mu", "-0.5", "--rho", "1", "--lyapunov",
                          "multiple", "--json", out_json], capsys)
    assert code == 0, err
    assert re.search(r"gamma of eq:Vssp: [0-9.]+ \(sampled, a lower estimate", out)
    assert re.search(r"minimum dwell time \(eq:mdt, eq:cdt_FTS\): tau >= [0-9.]+ V_sigma0\(x0\)\^0.5", out)
    assert "state-dependent dwell time (cor:sddt" in out
    dwell = json.loads(out_json.read_text())["dwell_time"]
    assert dwell["gamma_kind"] == "sampled" and dwell["gamma"] > 1 and dwell["min_dwell_coefficient"] > 0


def test_simulate_says_whether_the_theorem_covers_the_run(capsys, designs):
    req = designs["multiple_design"].dwell_time
    V0 = designs["multiple_design"].controller().lyapunov(np.array([1.0, 0.0, 1.0]), 0)
    need = req.min_dwell_coefficient * V0 ** 0.5
    fast, slow = need / 2, need * 2
    code, out, err = cli(["simulate", designs["multiple"], "--x0", "1,0,1", "--t-final", "6", "--switching",
                          f"periodic:{fast}"], capsys)
    assert code == 0 and "summary: run completed" in out
    assert "theorem: NOT covered by Theorem 3" in out and "does not test the theorem" in out
    code, out, err = cli(["simulate", designs["multiple"], "--x0", "1,0,1", "--t-final", "6", "--switching",
                          f"periodic:{slow}"], capsys)
    assert code == 0 and re.search(r"theorem: covered by Theorem 3 at the sampled gamma \(a lower estimate", out), out
    code, out, err = cli(["simulate", designs["common"], "--x0", "1,0,1", "--t-final", "2"], capsys)
    assert "theorem: covered by Theorem 1" in out


# --- 5. progress ----------------------------------------------------------------------------------
def test_progress_is_silent_off_a_terminal_and_when_quiet(monkeypatch, capsys):
    from paper_repro import progress

    assert not progress.enabled()  # pytest's stderr is not a terminal
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert progress.enabled()
    progress.set_quiet(True)
    try:
        assert not progress.enabled()
    finally:
        progress.set_quiet(False)


# --- 6. a CLI that answers at once ----------------------------------------------------------------
def test_every_option_has_help_and_no_unshipped_file_is_named():
    from paper_repro.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        for action in p._actions:
            assert action.help, (name, action.dest)
        text = p.format_help()
        assert "DESIGN.md" not in text and "../shared" not in text, name


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"paper-repro {paper_repro.__version__}"


def _run_limited(args, **kw):
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    env = dict(os.environ, PYTHONWARNINGS="error::RuntimeWarning")
    return subprocess.run([sys.executable, "-m", "paper_repro.cli", *map(str, args)], capture_output=True, text=True,
                          preexec_fn=limit, env=env, timeout=120, **kw)


def test_subprocesses_under_a_memory_limit(tmp_path, designs):
    """Real processes, address space limited: bad input, a huge signal, a malformed file: one line, no traceback,
    and the fast path does not import the heavy modules."""
    cases = [
        (["design", tmp_path / "missing.toml", "--mu", "-0.5", "--rho", "1"], 2, "cannot read system file"),
        (["simulate", designs["common"], "--x0", "1,0,0", "--t-final", "1e12", "--switching", "periodic:1e-12"], 2,
         "segments"),
        (["design", write(tmp_path, "modes = [", "bad.toml"), "--mu", "-0.5", "--rho", "1"], 2, "not valid TOML"),
        (["design", write(tmp_path, CHAIN, "c.toml"), "--mu", "-2", "--rho", "1"], 3, "mu >= -1"),
    ]
    for args, code, match in cases:
        r = _run_limited(args)
        assert r.returncode == code, (args, r.stderr)
        assert re.search(match, one_line_error(r.stderr)), r.stderr
    uncontrollable = write(tmp_path, UNCONTROLLABLE_DEFECTIVE, "u.toml")
    for argv, code in ((["design", "missing.toml", "--mu", "0", "--rho", "1"], 2),
                       (["repair", uncontrollable, "--out", str(tmp_path / "r.toml")], 2),
                       (["design", uncontrollable, "--mu", "-0.5", "--rho", "1"], 2)):
        probe = subprocess.run([sys.executable, "-c", f"import sys\nfrom paper_repro.cli import main\n"
                                f"print(main({argv!r}))\nprint(sorted(m for m in ('cvxpy', 'sympy', 'matplotlib', "
                                "'scipy', 'control', 'numba') if m in sys.modules))"],
                               capture_output=True, text=True, timeout=60)
        assert probe.stdout.split() == [str(code), "[]"], probe.stdout + probe.stderr
    assert re.search(r"mode 2: .*Kalman rank 2 < n = 5.*eigenvalue\(s\) of A: 2, 2, 2$", one_line_error(probe.stderr))


def test_a_diverging_unverified_design_exits_4_in_a_subprocess(tmp_path, designs):
    """End to end: a plant edited to A + 5 I (loaded with --no-verify) makes the loop diverge; the run
    stops there, exit 4, one line, and the CSV holds what was computed."""
    data = json.loads(Path(designs["common"]).read_text())
    for md in data["modes"]:
        md["A"] = (np.array(md["A"]) + 5 * np.eye(3)).tolist()
    path, out_csv = write(tmp_path, json.dumps(data), "flipped.json"), tmp_path / "o.csv"
    r = _run_limited(["simulate", path, "--x0", "1,0,1", "--t-final", "100", "--out", out_csv])
    assert r.returncode == 3 and "re-verification" in one_line_error(r.stderr)
    r = _run_limited(["simulate", path, "--x0", "1,0,1", "--t-final", "100", "--out", out_csv, "--no-verify"])
    assert r.returncode == 4, r.stderr
    assert "did not complete" in one_line_error(r.stderr) and "diverges" in r.stdout
    assert "UNVERIFIED DESIGN" in r.stdout and "theorem: NOT established: unverified design" in r.stdout
    assert len(out_csv.read_text().splitlines()) > 2


# --- 7. the API users expect ----------------------------------------------------------------------
def test_package_exposes_the_entry_points_lazily():
    """``import paper_repro`` loads none of the numerics; every exported name resolves; a submodule's
    name is the module (no function shadows it), before and after the module is imported."""
    probe = subprocess.run([sys.executable, "-c", "import sys, paper_repro\n"
                            "print(len(paper_repro.__all__), 'numpy' in sys.modules, 'cvxpy' in sys.modules)"],
                           capture_output=True, text=True, timeout=60)
    assert probe.stdout.split() == [str(len(paper_repro.__all__)), "False", "False"], probe.stderr
    assert {"SwitchedLinearSystem", "Design", "HomogeneousNorm", "HomogeneousController", "PeriodicSwitching",
            "simulate_batch"} <= set(paper_repro.__all__)
    assert all(getattr(paper_repro, name) is not None for name in paper_repro.__all__)
    import paper_repro.design as design_module
    import paper_repro.repair as repair_module
    import paper_repro.simulate as simulate_module

    assert design_module.design is design and simulate_module.simulate is simulate and callable(repair_module.repair)
    assert simulate_module.MAX_T_EVAL > 0 and paper_repro.simulate is simulate_module
    assert paper_repro.SwitchedLinearSystem is SwitchedLinearSystem and paper_repro.Design is Design
    submodules = {p.stem for p in Path(paper_repro.__file__).parent.iterdir()}
    assert not submodules & set(paper_repro.__all__), "an exported name shadows a submodule"


def test_to_statespace_and_the_sign_convention(designs):
    d, system = designs["common_design"], designs["system"]
    plants, loops = system.to_statespace(), d.to_statespace()
    for plant, loop, md in zip(plants, loops, d.modes):
        assert isinstance(plant, control.StateSpace) and isinstance(loop, control.StateSpace)
        K_pc = -md.K0  # python-control's u = -K x for the paper's u = +K0 x
        np.testing.assert_allclose(plant.A - plant.B @ K_pc, loop.A, atol=1e-12)
        np.testing.assert_allclose(control.poles(loop), 0, atol=1e-4)  # A0 nilpotent (Lemma lem:Matrix)
    back = SwitchedLinearSystem.from_statespace(plants)
    assert all(np.array_equal(a, b) for a, b in zip(back.A, system.A))


def test_public_design_methods_have_docstrings():
    for f in (Design.save, Design.load, Design.system, Design.to_statespace, SwitchedLinearSystem.to_statespace):
        assert f.__doc__ and len(f.__doc__.split()) > 8, f


def test_switching_spec_parse_rules_shared_with_the_api():
    with pytest.raises(ModelError, match="period T must be > 0"):
        parse_switching_spec("periodic:0", n_modes=2)
    with pytest.raises(ModelError, match="period T must be > 0"):
        PeriodicSwitching(period=0, n_modes=2)


# --- second pass over the issue: fresh cases a new user meets ---------------------------------------
ONE_STATE = "[[modes]]\nA = [[0]]\nB = [[1]]\n"  # m = n: G0 = 0, so every mu >= -1 is admissible


def _edited(tmp_path, designs, edit, which="common") -> str:
    data = json.loads(Path(designs[which]).read_text())
    edit(data)
    return write(tmp_path, json.dumps(data), "edited.json")


def test_a_tiny_x0_gets_its_bound_report(capsys, designs):
    """x0 = 1e-12 is within the data's magnitudes; the settle level a millionth of V(0) below it is
    a derived number, not data, and is not held to them (it was refused after the run: exit 2, 'level')."""
    code, out, err = cli(["simulate", designs["common"], "--x0", "1e-12,0,0", "--t-final", "1"], capsys)
    assert code == 0 and err == "", err
    assert "within the bound" in out and "decay V(t) <= envelope" in out and "holds" in out


@pytest.mark.parametrize("mu", ["-1", "5", "10"])
def test_degrees_up_to_the_limit_compute_at_the_extreme_states(tmp_path, capsys, mu):
    """At |mu| <= MU_MAX the law, the settling event and the bounds stay finite from x0 = 1e12 and 1e-12
    (at mu = 5 the settle event after 1e-31 s steps was located before the last sample: 't must be
    strictly increasing', exit 2), and a multiple-Lyapunov design of one state (Powell's search of
    gamma on a one-dimensional sphere stepped on 0) warns of nothing."""
    out_file = tmp_path / "one.json"
    code, out, err = cli(["design", write(tmp_path, ONE_STATE), "--mu", mu, "--rho", "1", "--lyapunov", "multiple",
                          "--json", out_file], capsys)
    assert code == 0, err
    for x0 in ("1e12", "1e-12"):
        code, out, err = cli(["simulate", out_file, "--x0", x0, "--t-final", "10"], capsys)
        assert code == 0 and err == "" and "summary: run completed" in out, (x0, out, err)
    d = Design.load(out_file)
    res = simulate(system=d.system(), controller=d.controller(), x0=[1e12], t_final=10.0)
    assert res.completed and np.all(np.diff(res.t) > 0)


def test_a_degree_beyond_the_float64_limit_exit_2(tmp_path, capsys, designs):
    code, out, err = cli(["design", write(tmp_path, ONE_STATE), "--mu", "30", "--rho", "1"], capsys)
    assert code == 2 and re.search(r"--mu = 30: \|mu\| > 10 .*float64", one_line_error(err))
    with pytest.raises(ModelError, match=r"mu = 11: \|mu\| > 10"):
        design(SwitchedLinearSystem.from_toml(write(tmp_path, ONE_STATE)), mu=11, rho=1)
    edited = _edited(tmp_path, designs, lambda d: d.update(mu=1e12))
    code, out, err = cli(["simulate", edited, "--x0", "1,0,0", "--t-final", "1", "--no-verify"], capsys)
    assert code == 2 and "edited.json: mu = 1e+12" in one_line_error(err)  # was exit 1, OverflowError


def test_a_design_file_below_mu_minus_one_fails_reverification(tmp_path, capsys, designs):
    edited = _edited(tmp_path, designs, lambda d: d.update(mu=-2))
    code, out, err = cli(["simulate", edited, "--x0", "1,0,0", "--t-final", "1"], capsys)
    assert code == 3 and "mu = -2 < -1, outside the theorems' range" in one_line_error(err)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(checks="x"), "checks must be an object"),
    (lambda d: d["checks"].update(extra={"value": 1}), 'checks.extra must be an object with a boolean "holds"'),
    (lambda d: d.update(notes=5), "notes must be a list of strings"),
    (lambda d: d.update(certified="yes"), "certified must be true, false or null"),
    (lambda d: d.update(rho_bracket=[1, 2, 3]), "rho_bracket must be null or a list"),
    (lambda d: d.update(cond_bound=0.5), "cond_bound must be >= 1"),
    (lambda d: d["modes"][0].update(K=[[1e300, 1e300, 1e300]]), r"modes\[1\]\.K: an entry of magnitude 1e\+300"),
    (lambda d: d.update(rho=1e-300), "rho: magnitude"),
    (lambda d: d.update(dwell_time="x"), "dwell_time must be an object with the fields mu, rho_min"),
])
def test_a_design_file_s_other_entries_are_typed(tmp_path, capsys, designs, edit, match):
    """Entries beside the matrices (a report's checks, notes, ...) were read untyped: a string for
    ``checks`` or an int for ``notes`` exited 1; a K of 1e300 under --no-verify warned of overflow."""
    code, out, err = cli(["simulate", _edited(tmp_path, designs, edit), "--x0", "1,0,0", "--t-final", "1",
                          "--no-verify"], capsys)
    assert code == 2 and re.search(match, one_line_error(err)), err


def test_a_dwell_time_entry_is_typed(tmp_path, capsys, designs):
    edited = _edited(tmp_path, designs, lambda d: d["dwell_time"].update(gamma="x"), which="multiple")
    code, out, err = cli(["simulate", edited, "--x0", "1,0,0", "--t-final", "1"], capsys)
    assert code == 2 and "dwell_time.gamma: cannot read 'x'" in one_line_error(err)


def test_deeply_nested_files_exit_2(tmp_path, capsys, designs):
    nested = write(tmp_path, "[" * 100_000 + "]" * 100_000, "deep.json")
    code, out, err = cli(["simulate", nested, "--x0", "1,0,0", "--t-final", "1"], capsys)
    assert code == 2 and "nested too deeply" in one_line_error(err)  # was exit 1, RecursionError
    deep = write(tmp_path, "[[modes]]\nA = " + "[" * 50_000 + "]" * 50_000 + "\nB = [[1]]\n", "deep.toml")
    code, out, err = cli(["design", deep, "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 2 and "nested too deeply" in one_line_error(err)


def test_disturbances_obey_the_number_rules_and_the_step_budget(capsys, designs):
    """A sine faster than the step cap can follow is refused up front with the number it needs
    (sin:1:1e300 ran into the cap after ~10 s); an atol that cannot be met stops at once, saying so
    (it spent 200000 zero-length steps)."""
    base = ["simulate", designs["common"], "--x0", "1,0,0", "--t-final", "1"]
    code, out, err = cli(base + ["--disturbance", "sin:1:1e6"], capsys)
    assert code == 2 and re.search(r"has 3\.18e\+05 half-periods.* allows 200000", one_line_error(err))
    code, out, err = cli(base + ["--atol", "1e-300"], capsys)
    assert code == 4 and "made no progress at t = 0" in one_line_error(err) and "atol" in err


def test_simulate_checks_its_caps_and_recording_times(designs):
    d = designs["common_design"]
    kw = dict(system=d.system(), controller=d.controller(), x0=[1.0, 0.0, 0.0], t_final=1.0,
              switching=PeriodicSwitching(period=1.0, n_modes=2))
    for bad, match in [({"max_steps": -1}, "max_steps must be an integer in"), ({"max_steps": 1.5}, "integer"),
                       ({"rtol": "x"}, "rtol: cannot read"), ({"max_wall_time": float("nan")}, "non-finite"),
                       ({"t_eval": np.zeros(10**6 + 1)}, "at most 1000000"), ({"t_eval": ["a"]}, r"t_eval\[1\]")]:
        with pytest.raises(ModelError, match=match):
            simulate(**kw, **bad)


@pytest.mark.parametrize("shapes, match", [(((2, 2), (2, 1), (2, 0)), "mode 1, E: expected a non-empty matrix"),
                                           (((0, 0), (0, 1), None), "mode 1, A: expected a non-empty matrix")])
def test_empty_arrays_are_refused_like_empty_lists(shapes, match):
    mode = tuple(np.zeros(s) for s in shapes if s is not None)
    with pytest.raises(ModelError, match=match):  # an (0, 0) A was an IndexError; an (n, 0) E was accepted
        SwitchedLinearSystem.from_arrays(modes=[mode])


@pytest.mark.parametrize("argv, match", [
    (["audit", "--json", "."], "--json '.': is a directory"),
    (["audit", "--markdown", "missing/dir/a.md"], "--markdown missing/dir/a.md: the folder missing/dir does not exist"),
    (["figures", "--outdir", "a.txt/sub"], "--outdir a.txt/sub: a.txt is a file, not a folder"),
    (["figures", "--audit-markdown", "."], "--audit-markdown '.': is a directory"),
])
def test_audit_and_figures_check_their_outputs_before_working(tmp_path, monkeypatch, capsys, argv, match):
    """They exited 1 (IsADirectoryError, FileExistsError) after the whole audit (~50 s) or at once."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.txt").write_text("")
    code, out, err = cli(argv, capsys)
    assert code == 2 and match in one_line_error(err) and out == ""


def test_sampled_runs_refuse_what_memory_cannot_hold(designs):
    """The grid's modes and the samples of a sampled or batch run were allocated whatever their size
    (100 runs of 1e7 steps: MemoryError, exit 1); now refused up front with the size. In a subprocess
    under the memory limit, so that a regression fails instead of filling the machine."""
    script = (
        "import numpy as np\nfrom paper_repro.design import Design\n"
        "from paper_repro.sampled import simulate_batch, simulate_sampled\n"
        "from paper_repro.signals import PeriodicSwitching\nfrom paper_repro.errors import ModelError\n"
        f"d = Design.load({designs['common']!r})\nsw = PeriodicSwitching(period=1e3, n_modes=2)\n"
        "for run in (lambda: simulate_batch(d.system(), d.controller(), x0=np.ones((100, 3)), t_final=10, h=1e-6,"
        " switching=sw), lambda: simulate_sampled(d.system(), d.controller(), x0=[1, 0, 0], t_final=1e3, h=1e-9,"
        " switching=sw)):\n"
        "    try:\n        run()\n    except ModelError as exc:\n        print(exc)\n")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                       preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT)))
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 2 and all(re.search(r"need [0-9.e+]+ MiB; at most 1024 MiB", ln) for ln in lines), r
    assert lines[0].startswith("100 trajectories of 10000000 steps")
