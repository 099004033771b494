"""Tests of the command line: `paper-repro design` and `simulate` exit codes, messages, JSON and CSV (docs/contracts.md)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paper_repro.cli import main

TWO_CHAINS = """name = "two chains"
[[modes]]
A = [[0, 1, 0], [0, 0, 2], [0, 0, 0]]
B = [[0], [0], [1]]
[[modes]]
A = [[0, 2, 0], [0, 0, 1], [0, 0, 0]]
B = [[0], [0], ["1/2"]]
"""

# x1' = x2 vs x1' = x3: chains of different structure, no common G0 (see test_homogeneity)
NO_COMMON_G0 = """[[modes]]
A = [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
B = [[0], [0], [1]]
[[modes]]
A = [[0, 0, 1], [1, 0, 0], [0, 0, 0]]
B = [[0], [0], [1]]
"""

# The unactuated coupling x1' = +-x2 changes sign between modes. With B = e2 the (1,1) entry of the
# LMI block of eq:homogeneous_identitiesf is 2 a x12 + 2 rho g1 x11 (a = +-1, g1 > 0, x11 > 0), so a
# common X needs x12 < 0 and -x12 < 0 at once: impossible; each mode alone is feasible.
SIGN_FLIP = """[[modes]]
A = [[0, 1], [0, 0]]
B = [[0], [1]]
[[modes]]
A = [[0, -1], [0, 0]]
B = [[0], [1]]
"""

UNCONTROLLABLE = """[[modes]]
A = [[0, 1], [0, 0]]
B = [[0], [1]]
[[modes]]
A = [[1, 0], [0, -3]]
B = [[1], [0]]
"""


def write(tmp_path: Path, text: str, name: str = "sys.toml") -> str:
    f = tmp_path / name
    f.write_text(text)
    return str(f)


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_design_success_writes_the_design_file(tmp_path, capsys):
    out_json = tmp_path / "d.json"
    code, out, err = run(["design", write(tmp_path, TWO_CHAINS), "--mu", "-0.2", "--rho", "1", "--json",
                          str(out_json)], capsys)
    assert code == 0, err
    assert "exact certificate: certified" in out
    d = json.loads(out_json.read_text())
    assert d["schema"] == "paper-repro/design/1"
    assert d["system"] == {"name": "two chains", "n": 3, "m": 1, "modes": 2}
    assert d["mu"] == -0.2 and d["rho"] == 1.0 and d["lyapunov"] == "common"
    np.testing.assert_allclose(d["Gd"], np.diag([1.4, 1.2, 1.0]), atol=1e-12)  # I + mu diag(-2, -1, 0)
    assert all(c["holds"] for c in d["checks"].values())
    assert d["certified"] is True
    P = [np.array(md["P"]) for md in d["modes"]]
    np.testing.assert_array_equal(P[0], P[1])  # common Lyapunov function: one P
    for md in d["modes"]:
        A0, B, K0 = (np.array(md[k]) for k in ("A0", "B", "K0"))
        np.testing.assert_allclose(A0, np.array(md["A"]) + B @ K0, atol=1e-12)


def test_design_per_mode_dilation_json(tmp_path, capsys):
    out_json = tmp_path / "d.json"
    code, out, err = run(["design", write(tmp_path, NO_COMMON_G0), "--mu", "-0.2", "--rho", "0.5", "--dilation",
                          "per-mode", "--json", str(out_json)], capsys)
    assert code == 0, err
    assert "do not cover switching" in out
    d = json.loads(out_json.read_text())
    assert d["G0"] is None and d["Gd"] is None and d["dilation"] == "per-mode"
    assert all("Gd" in md and "G0" in md for md in d["modes"])
    assert not np.allclose(d["modes"][0]["G0"], d["modes"][1]["G0"])


@pytest.mark.parametrize(
    "text, args, match",
    [
        (NO_COMMON_G0, ["--mu", "-0.2", "--rho", "1"], "NoCommonDilationError: no common G0.*rank"),
        (TWO_CHAINS, ["--mu", "0.6", "--rho", "1"], r"not anti-Hurwitz at mu = 0.6.*\(-oo, 1/2\)"),
        (SIGN_FLIP, ["--mu", "-0.5", "--rho", "1"], "LMIInfeasibleError.*each mode alone.*multiple"),
    ],
)
def test_design_hypothesis_failures_exit_3(tmp_path, capsys, text, args, match):
    code, out, err = run(["design", write(tmp_path, text), *args], capsys)
    assert code == 3
    assert len(err.strip().splitlines()) == 1
    import re

    assert re.search(match, err), err


def test_sign_flip_is_feasible_with_multiple_lyapunov_functions(tmp_path, capsys):
    code, out, err = run(["design", write(tmp_path, SIGN_FLIP), "--mu", "-0.5", "--rho", "1", "--lyapunov",
                          "multiple"], capsys)
    assert code == 0, err


@pytest.mark.parametrize(
    "text, args, match",
    [
        (UNCONTROLLABLE, ["--mu", "-0.2", "--rho", "1"], "mode 2: .*not controllable.*-3"),
        ("[[modes]]\nA = [[0, 1]]\nB = [[0]]\n", ["--mu", "-0.2", "--rho", "1"], "square"),
        ("modes = [", ["--mu", "-0.2", "--rho", "1"], "not valid TOML"),
        (TWO_CHAINS, ["--mu", "-0.2", "--rho", "-1"], "--rho must be > 0"),
        (TWO_CHAINS, ["--mu", "nan", "--rho", "1"], "--mu: non-finite value"),
    ],
)
def test_design_bad_input_exit_2(tmp_path, capsys, text, args, match):
    code, out, err = run(["design", write(tmp_path, text), *args], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    import re

    assert re.search(match, err), err


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "missing.toml", "--mu", "-0.2", "--rho", "1"],
        ["design", "x.toml", "--mu", "-0.2"],  # neither --rho nor --max-rho
        ["design", "x.toml", "--mu", "-0.2", "--rho", "1", "--max-rho"],
        ["design", "x.toml", "--mu", "abc", "--rho", "1"],
        ["design", "x.toml", "--mu", "-0.2", "--rho", "1", "--lyapunov", "both"],
    ],
)
def test_design_bad_options_exit_2_one_line(tmp_path, argv):
    """Through the real console entry point: exit 2, one line on stderr, no traceback."""
    proc = subprocess.run([sys.executable, "-m", "paper_repro.cli", *argv], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr


# --- simulate -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("design")
    system = d / "sys.toml"
    system.write_text(TWO_CHAINS)
    out = d / "design.json"
    assert main([ "design", str(system), "--mu", "-0.5", "--rho", "1", "--json", str(out)]) == 0
    return out


def test_simulate_writes_the_csv_of_design_md(design_file, tmp_path, capsys):
    csv = tmp_path / "run.csv"
    code, out, err = run(["simulate", str(design_file), "--x0", "1,0,0", "--t-final", "4",
                          "--switching", "periodic:0.5", "--out", str(csv)], capsys)
    assert code == 0, err
    assert csv.read_text().splitlines()[0] == "t,sigma,x1,x2,x3,u1,V"
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    t, sigma, V = data[:, 0], data[:, 1], data[:, -1]
    assert np.all(np.diff(t) >= 0) and t[0] == 0
    # modes numbered from 1 (docs/contracts.md); periodic:0.5 puts mode 2 on [0.5, 1)
    assert set(np.unique(sigma)) <= {1.0, 2.0} and sigma[0] == 1
    assert np.all(sigma[(t > 0.55) & (t < 0.95)] == 2)
    # finite time (mu = -1/2): V reaches the settling threshold well inside 4 s, and the output says so
    assert "stop reason: settled" in out and V[-1] < 1e-5 * V[0]
    # the measured decay and settling time beside the theorem's bounds (common design: Theorem 1)
    assert re.search(r"on the whole run \(one Lyapunov function, Theorem 1\), allowing .* relative for the "
                     r"integration tolerance: holds", out)
    assert re.search(r"measured [0-9.]+ s, bound [0-9.]+ s from V\(0\) \(eq:finite_time_stability\), allowing .* relative "
                     r"for the integration tolerance: within the bound", out), out


@pytest.mark.parametrize("args, match", [
    (["--x0", "1,0", "--t-final", "1"], "--x0 has 2 entries"),
    (["--x0", "1,nan,0", "--t-final", "1"], "non-finite"),
    (["--x0", "1,a,0", "--t-final", "1"], "--x0"),
    (["--x0", "1,0,0", "--t-final", "0"], "--t-final"),
    (["--x0", "1,0,0", "--t-final", "-2"], "--t-final"),
    (["--x0", "1,0,0", "--t-final", "1", "--switching", "periodic:-1"], "period"),
    (["--x0", "1,0,0", "--t-final", "1", "--switching", "wobbly:3"], "switching"),
    (["--x0", "1,0,0", "--t-final", "1", "--switching", "random:0.1"], "random"),
])
def test_simulate_bad_input_exit_2_one_line(design_file, capsys, args, match):
    code, out, err = run(["simulate", str(design_file), *args], capsys)
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and match in err, err


@pytest.mark.parametrize("rows, match", [
    ("time,mode\n0,1\n0.5,3\n", "mode"),        # names a missing mode
    ("time,mode\n0,1\n0.7,2\n0.3,1\n", "increas"),  # out of order
    ("time,mode\n0,1\n0.5,x\n", "not an integer"),
])
def test_simulate_bad_switching_table_exit_2(design_file, tmp_path, capsys, rows, match):
    table = tmp_path / "sw.csv"
    table.write_text(rows)
    code, out, err = run(["simulate", str(design_file), "--x0", "1,0,0", "--t-final", "1",
                          "--switching", f"table:{table}"], capsys)
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and match in err.lower(), err


def test_simulate_table_switching_is_followed(design_file, tmp_path, capsys):
    table = tmp_path / "sw.csv"
    table.write_text("time,mode\n0,2\n0.25,1\n")
    csv = tmp_path / "run.csv"
    code, out, err = run(["simulate", str(design_file), "--x0", "0,1,0", "--t-final", "1",
                          "--switching", f"table:{table}", "--out", str(csv)], capsys)
    assert code == 0, err
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    t, sigma = data[:, 0], data[:, 1]
    assert np.all(sigma[t < 0.24] == 2) and np.all(sigma[t > 0.26] == 1)


def test_simulate_unreadable_design_exit_2(tmp_path, capsys):
    bad = tmp_path / "d.json"
    bad.write_text("{not json")
    code, out, err = run(["simulate", str(bad), "--x0", "1", "--t-final", "1"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    code, out, err = run(["simulate", str(tmp_path / "missing.json"), "--x0", "1", "--t-final", "1"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err


def test_infeasible_rho_reports_the_largest_feasible_rho(tmp_path, capsys):
    """In the user's coordinates rho = 1000 is beyond the cond bound and the error names the largest rho
    shown feasible there; by default (--coordinates auto) the same design goes through in solver
    coordinates (for mu != 0 every rho > 0 is feasible: synthesis.dilate), certified."""
    system = write(tmp_path, TWO_CHAINS)
    code, out, err = run(["design", system, "--mu", "-0.5", "--rho", "1000"], capsys)
    assert code == 0 and "exact certificate: certified" in out and "solver coordinates" in out, err
    for extra in (["--coordinates", "user"], ["--lyapunov", "multiple"]):
        code, out, err = run(["design", system, "--mu", "-0.5", "--rho", "1000", *extra], capsys)
        assert code == 3 and len(err.strip().splitlines()) == 1, err
        found = re.findall(r"largest rho shown feasible at these settings is ([0-9.e+-]+)", err)
        assert found, err
        # the reported rho is feasible (the smallest of the per-mode ones for multiple: the LMIs get
        # easier as rho decreases, rho (Gd X + X Gd^T) > 0): designing at it succeeds
        rho = min(found, key=float)
        code, out, err = run(["design", system, "--mu", "-0.5", "--rho", rho, "--no-certify", *extra], capsys)
        assert code == 0, err


def test_simulate_with_a_disturbance_runs_to_t_final_and_reports_the_residual(design_file, tmp_path, capsys):
    csv = tmp_path / "run.csv"
    code, out, err = run(["simulate", str(design_file), "--x0", "1,0,0", "--t-final", "3", "--switching",
                          "periodic:0.5", "--disturbance", "sin:0.5:10", "--out", str(csv)], capsys)
    assert code == 0, err
    # no settle event under a disturbance: the run reaches t_final, and the output says what the state does
    assert "stop reason: t_final" in out and "residual over the last 20% of the run" in out
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data[-1, 0] == pytest.approx(3.0, abs=0) and np.all(np.isfinite(data))
    # the disturbance acts: the undisturbed run from the same x0 settles, this one keeps moving (V > 0 at the end)
    assert data[-1, -1] > 0


@pytest.mark.parametrize("spec, match", [
    ("sin:0.5", "expected sin:A:W or const:V"),
    ("sin:1,2:3", "2 components, but E has p = 1"),
    ("const:x", "cannot read 'x' as a finite real number"),
    ("const:1e200", "the value V: magnitude 1e+200 outside"),
    ("sin:1:1e300", "the frequency W: magnitude"),
    ("sin:1e-300:1", "the amplitude A: magnitude"),
    ("sin:1:nan", "non-finite"),
    ("const:inf", "non-finite"),
    ("cos:1:2", "expected sin:A:W or const:V"),
])
def test_simulate_bad_disturbance_exit_2(design_file, capsys, spec, match):
    code, out, err = run(["simulate", str(design_file), "--x0", "1,0,0", "--t-final", "1", "--disturbance", spec],
                         capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err, err


def test_disturbance_spec_values():
    from paper_repro.signals import parse_disturbance_spec

    w = parse_disturbance_spec("sin:0.5,0.4:2", p=2)
    assert np.allclose(w(0.25, None), [0.5 * np.sin(0.5), 0.4 * np.sin(0.5)], rtol=1e-15, atol=0)
    c = parse_disturbance_spec("const:0.3", p=3)
    assert np.array_equal(c(7.0, None), [0.3, 0.3, 0.3])


def test_a_closed_output_pipe_stops_quietly_with_141():
    """`paper-repro ... | head`: the reader is gone before the command writes; no traceback, no
    'unexpected error', exit 141 (docs/contracts.md)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run([sys.executable, "-m", "paper_repro.cli", "where", "--list"], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write_end)
    assert done.returncode == 141, done.stderr
    assert done.stderr == ""
