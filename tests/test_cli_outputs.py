"""Outputs that are never lost or half-written, options read as users type them, solver outcomes named
right, honest run summaries, progress, and a design run on another plant (issue 19, items 2-7),
through the CLI in process (``main([...])``) and the API."""

from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from paper_repro import outputs, progress, validation
from paper_repro.cli import build_parser, main
from paper_repro.design import Design, design
from paper_repro.errors import ModelError
from paper_repro.model import SwitchedLinearSystem
from paper_repro.signals import PeriodicSwitching
from paper_repro.simulate import simulate
from test_cli import TWO_CHAINS  # the two chains of tests/test_cli.py

ROOT = Path(__file__).resolve().parent.parent


def cli(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("outputs")
    (d / "sys.toml").write_text(TWO_CHAINS)
    system = SwitchedLinearSystem.from_toml(d / "sys.toml")
    dsg = design(system, mu=-0.5, rho=1.0)
    dsg.save(d / "d.json")
    return {"dir": d, "system": d / "sys.toml", "design": d / "d.json", "obj": dsg}


@pytest.fixture
def readonly_dir(tmp_path):
    """A folder nobody may write to, root included: mode 0o555 and, when that does not stop this
    process (root), the immutable attribute (chattr +i), else a read-only tmpfs mounted on it."""
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    undo = []
    if _writable(folder):
        if subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode == 0:
            undo.append(["chattr", "-i", str(folder)])
        elif subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)],
                            capture_output=True).returncode == 0:
            undo.append(["umount", str(folder)])
    if _writable(folder):
        pytest.skip("no way to make a folder read-only for this process (root without chattr or mount)")
    yield folder
    for cmd in undo:
        subprocess.run(cmd, check=True)
    folder.chmod(0o755)


def _writable(folder: Path) -> bool:
    try:
        (folder / "probe").write_text("x")
    except OSError:
        return False
    (folder / "probe").unlink()
    return True


# --- 2. outputs -----------------------------------------------------------------------------------
def test_unwritable_outputs_exit_2_before_any_work(files, readonly_dir, capsys, monkeypatch):
    # os.access says yes to root, the trial write does not; the design child process is never started
    monkeypatch.setattr("paper_repro.cli.design.in_child", lambda *a, **k: pytest.fail("computed before refusing"))
    cases = [
        (["design", files["system"], "--mu", "-0.5", "--rho", "1", "--json", readonly_dir / "d.json"], str(readonly_dir)),
        (["design", files["system"], "--mu", "-0.5", "--rho", "1", "--json", "/sys/x.json"], "/sys"),
        (["design", files["system"], "--mu", "-0.5", "--rho", "1", "--json", "/dev/full"], "not a regular file"),
        (["repair", files["system"], "--out", "/sys/x.toml"], "/sys"),
        (["simulate", files["design"], "--x0", "1,0,0", "--t-final", "1", "--out", readonly_dir / "r.csv"], "ro"),
        (["audit", "--only", "ex1.modes_controllable", "--json", readonly_dir / "a.json"], "ro"),
        (["figures", "--outdir", readonly_dir / "figs"], "ro"),
    ]
    for argv, match in cases:
        code, out, err = cli(argv, capsys)
        assert code == 2 and out == "" and match in one_line(err), (argv, err)
    with pytest.raises(ModelError, match="cannot create a file in"):
        files["obj"].save(readonly_dir / "d.json")
    with pytest.raises(ModelError, match="not a regular file"):
        files["obj"].save("/dev/full")


def test_an_output_naming_an_input_is_refused(files, tmp_path, capsys):
    table = tmp_path / "sw.csv"
    table.write_text("time,mode\n0,1\n0.5,2\n")
    before = {p: p.read_bytes() for p in (files["system"], files["design"], table)}
    for argv in (["design", files["system"], "--mu", "-0.5", "--rho", "1", "--json", files["system"]],
                 ["simulate", files["design"], "--x0", "1,0,0", "--t-final", "1", "--out", files["design"]],
                 ["simulate", files["design"], "--x0", "1,0,0", "--t-final", "1", "--switching", f"table:{table}",
                  "--out", table],
                 ["repair", files["system"], "--out", files["system"]],
                 ["audit", "--json", tmp_path / "a", "--markdown", tmp_path / "a"]):
        code, out, err = cli(argv, capsys)
        assert code == 2 and "names an input of the command" in one_line(err), (argv, err)
    assert before == {p: p.read_bytes() for p in before}


def test_writes_are_atomic_complete_or_none(tmp_path, files, monkeypatch):
    target = tmp_path / "f.txt"
    outputs.write_text(target, "old\n")
    for exc in (RuntimeError("disk on fire"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with outputs.atomic_path(target) as tmp:
                tmp.write_text("half")
                raise exc
        assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]
    # a CSV interrupted while being written: the old file stays, no temporary file
    res = files["obj"]
    run = simulate(res.system(), res.controller(), x0=[1, 0, 0], t_final=0.5,
                   switching=PeriodicSwitching(period=0.25, n_modes=2))
    run.to_csv(tmp_path / "r.csv")
    good = (tmp_path / "r.csv").read_text()

    def half_then_ctrl_c(path, *args, **kwargs):
        Path(path).write_text("t,sigma\n1,")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savetxt", half_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        run.to_csv(tmp_path / "r.csv")
    assert (tmp_path / "r.csv").read_text() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt", "r.csv"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((tmp_path / "r.csv").stat().st_mode) == 0o666 & ~umask  # as open(path, "w") would make it


def test_a_new_file_follows_the_umask_which_is_read_not_changed(tmp_path):
    """A new output gets 0o666 & ~umask, the umask read without setting it (setting and restoring it
    would change it for the pool's threads meanwhile)."""
    old = os.umask(0o027)
    try:
        assert outputs._umask() == 0o027 and os.umask(0o027) == 0o027
        outputs.write_text(tmp_path / "a.txt", "x")
        assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    finally:
        os.umask(old)


def test_a_closed_stdout_does_not_cancel_the_files(files, tmp_path, monkeypatch):
    """`... --json d.json | head -1`, the reader gone before the first line (a real pipe, its read end
    closed): exit 141, and the file is complete (it is written before the report is printed)."""
    def closed_stdout():
        read_end, write_end = os.pipe()
        os.close(read_end)
        monkeypatch.setattr(sys, "stdout", os.fdopen(write_end, "w"))

    out_json, out_csv = tmp_path / "d.json", tmp_path / "run.csv"
    closed_stdout()
    assert main(["design", str(files["system"]), "--mu", "-0.5", "--rho", "1", "--json", str(out_json)]) == 141
    closed_stdout()  # the CLI points a closed stdout at os.devnull once it has seen it: a new pipe
    assert main(["simulate", str(files["design"]), "--x0", "1,0,0", "--t-final", "2", "--out", str(out_csv)]) == 141
    monkeypatch.undo()
    assert Design.load(out_json).verified
    d = files["obj"]
    simulate(d.system(), d.controller(), x0=[1, 0, 0], t_final=2.0,
             switching=PeriodicSwitching(period=1.0, n_modes=2)).to_csv(tmp_path / "ref.csv")  # the CLI's default signal
    assert out_csv.read_text() == (tmp_path / "ref.csv").read_text()


# --- 3. options -----------------------------------------------------------------------------------
def test_option_values_may_begin_with_a_minus(files, tmp_path, capsys):
    code, out, err = cli(["simulate", files["design"], "--x0", "-1,0,0", "--t-final", "1"], capsys)
    assert code == 0 and "x0 = [-1.0, 0.0, 0.0]" in out, err
    code, out, err = cli(["design", files["system"], "--mu", "-1/3", "--rho", "1", "--no-certify"], capsys)
    assert code == 0 and "mu=-0.333333" in out, err
    assert build_parser().parse_args(["design", "g.toml", "--mu", "-1e-1", "--max-rho"]).mu == "-1e-1"
    code, out, err = cli(["simulate", files["design"], "--x0", "1,0,0", "--t-final", "-2"], capsys)
    assert code == 2 and "--t-final must be > 0, got -2" in one_line(err)
    with pytest.raises(SystemExit) as exc:  # a missing value is still an error, not the next option taken as one
        main(["design", str(files["system"]), "--mu", "--rho", "1"])
    assert exc.value.code == 2 and "argument --mu: expected one argument" in capsys.readouterr().err


def test_every_option_taking_a_value_takes_a_negative_one():
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    required = {"design": ["g.toml", "--mu", "0", "--rho", "1"], "simulate": ["d.json", "--x0", "1", "--t-final", "1"],
                "repair": ["g.toml", "--out", "o.toml"], "audit": [], "figures": [], "where": ["eq:u"]}
    checked = 0
    for name, parser in sub.items():
        for action in parser._actions:
            if action.option_strings and action.nargs is None and not action.choices:
                option, argv = action.option_strings[-1], list(required[name])
                if option in argv:
                    argv[argv.index(option) + 1] = "-1,2"
                else:
                    argv += [option, "-1,2"]
                assert getattr(build_parser().parse_args([name, *argv]), action.dest) == "-1,2", (name, option)
                checked += 1
    assert checked >= 15


def test_help_shows_values_not_names():
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    for name, parser in sub.items():
        text = parser.format_help()
        assert "`" not in text and "paper_repro.synthesis" not in text and "MU_MAX" not in text, name
    design_help = sub["design"].format_help()
    for value in (f"at most {validation.MAX_STATES} states and {validation.MAX_MODES} modes",
                  f"|mu| <= {validation.MU_MAX:g}", "(default: 10000)", "(default: 1.1)"):
        assert value in " ".join(design_help.split()), value
    assert "(default: 1e-09)" in " ".join(sub["simulate"].format_help().split())


# --- 4. solver outcomes ---------------------------------------------------------------------------
def chain(n: int) -> str:
    A = [[1 if j == i + 1 else 0 for j in range(n)] for i in range(n)]
    return f"[[modes]]\nA = {A}\nB = {[[0]] * (n - 1) + [[1]]}\n"


def test_an_lmi_infeasible_at_rho_is_exit_3_with_a_rho_that_designs(tmp_path, capsys):
    """An 8-state chain at mu = -0.1, rho = 1 solved in its own coordinates (it was exit 1,
    "SolverError", when CLARABEL said infeasible_inaccurate): exit 3, and the rho the message reports
    designs there. By default (--coordinates auto: solver coordinates, issue 21) rho = 1 designs."""
    path = tmp_path / "chain8.toml"
    path.write_text(chain(8))
    user = ["--coordinates", "user", "--no-certify"]
    code, out, err = cli(["design", path, "--mu", "-0.1", "--rho", "1", *user], capsys)
    line = one_line(err)
    assert code == 3 and "LMIInfeasibleError" in line and "infeasible at rho = 1" in line, line
    rho = re.search(r"try rho <= ([0-9.e+-]+)", line).group(1)
    code, out, err = cli(["design", path, "--mu", "-0.1", "--rho", rho, *user], capsys)
    assert code == 0, err
    code, out, err = cli(["design", path, "--mu", "-0.1", "--rho", "1"], capsys)
    assert code == 0 and "certified" in out, err


def test_infeasibility_reported_but_not_shown_is_exit_3_and_says_so(files, monkeypatch, capsys):
    """The solvers' statuses at rho = 1000 replaced by reports that are no proof (CLARABEL's
    infeasible_inaccurate on the problem and on the necessary condition, SCS's infeasible): exit 3,
    the message naming each report as such; the other rho are solved for real (the advice)."""
    import cvxpy as cp

    from paper_repro import synthesis

    real = synthesis._ModeSet.solve

    def reported(self, rho, solver, **kw):
        if rho != 1000 or kw.get("t_cap") is not None:
            return real(self, rho, solver, **kw)
        self.X.value = None
        return cp.INFEASIBLE if solver == "SCS" else cp.INFEASIBLE_INACCURATE

    monkeypatch.setattr(synthesis._ModeSet, "solve", reported)  # the design's child process inherits it
    code, out, err = cli(["design", files["system"], "--mu", "-0.5", "--rho", "1000", "--no-certify"], capsys)
    line = one_line(err)
    assert code == 3 and ("reported, not shown, by CLARABEL (infeasible_inaccurate), CLARABEL on the necessary "
                          "condition with Y eliminated (infeasible_inaccurate), SCS (infeasible)") in line, line
    assert re.search(r"try rho <= [0-9.]+", line)


def test_infeasible_at_every_rho_is_not_advised_a_smaller_rho(tmp_path, capsys):
    path = tmp_path / "flip.toml"  # x1' = +-x2: a common X needs x12 < 0 and x12 > 0 (tests/test_cli.py)
    path.write_text("[[modes]]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\n[[modes]]\nA = [[0, -1], [0, 0]]\nB = [[0], [1]]\n")
    for extra in (["--max-rho"], ["--rho", "1"]):
        code, out, err = cli(["design", path, "--mu", "-0.5", *extra], capsys)
        line = one_line(err)
        assert code == 3 and "a smaller rho does not help" in line and "try a smaller rho" not in line, line
        assert "try rho <=" not in line and "--lyapunov multiple" in line


# --- 5. honest summaries --------------------------------------------------------------------------
def test_a_sign_flipped_gain_is_reported_as_diverging(files, tmp_path, capsys):
    data = json.loads(files["design"].read_text())
    for md in data["modes"]:
        md["K"] = (-np.array(md["K"])).tolist()
    flipped = tmp_path / "flipped.json"
    flipped.write_text(json.dumps(data))
    code, out, err = cli(["simulate", flipped, "--x0", "1,0,0", "--t-final", "5", "--no-verify", "--out",
                          tmp_path / "o.csv"], capsys)
    line = one_line(err)
    assert code == 4 and "the run diverges" in line and "above the threshold 1000" in line and "V grew" in line
    assert "summary: UNVERIFIED DESIGN (--no-verify): run DIVERGING" in out
    assert (tmp_path / "o.csv").exists()
    # the same design unflipped, on the same horizon: no flag (it settles)
    code, out, err = cli(["simulate", files["design"], "--x0", "1,0,0", "--t-final", "5"], capsys)
    assert code == 0 and "run completed" in out


def test_per_mode_dilation_takes_multiple_lyapunov_functions_only(files, capsys):
    code, out, err = cli(["design", files["system"], "--mu", "-0.5", "--rho", "1", "--dilation", "per-mode",
                          "--lyapunov", "common"], capsys)
    assert code == 2 and "--lyapunov common is not possible" in one_line(err)
    with pytest.raises(ModelError, match="lyapunov='common' is not possible"):
        design(files["obj"].system(), mu=-0.5, rho=1, dilation="per-mode", lyapunov="common")
    assert design(files["obj"].system(), mu=-0.5, rho=1, dilation="per-mode", certify=False).lyapunov == "multiple"


def test_a_design_file_with_a_wrong_mode_count_is_refused(files, tmp_path, capsys):
    data = json.loads(files["design"].read_text())
    data["system"]["modes"] = 3
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    code, out, err = cli(["simulate", bad, "--x0", "1,0,0", "--t-final", "1"], capsys)
    assert code == 2 and "system.modes = 3 but the file has 2 mode entries" in one_line(err)


def test_endless_and_bom_inputs(files, tmp_path, capsys):
    code, out, err = cli(["design", "/dev/zero", "--mu", "-0.5", "--rho", "1"], capsys)
    assert code == 2 and f"more than {validation.MAX_FILE_BYTES} bytes" in one_line(err)
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + TWO_CHAINS.encode())
    assert SwitchedLinearSystem.from_toml(bom).N == 2
    bom_json = tmp_path / "bom.json"
    bom_json.write_bytes(b"\xef\xbb\xbf" + files["design"].read_bytes())
    assert Design.load(bom_json).verified
    # a pipe (as `paper-repro simulate <(cat d.json)` gives) can be read once only: it is read once
    fifo = tmp_path / "design.fifo"
    os.mkfifo(fifo)
    writer = threading.Thread(target=fifo.write_bytes, args=(files["design"].read_bytes(),))
    writer.start()
    code, out, err = cli(["simulate", fifo, "--x0", "1,0,0", "--t-final", "1"], capsys)
    writer.join()
    assert code == 0 and "summary: run completed" in out, err


def test_the_readme_states_the_limits_of_validation():
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"at most {validation.MAX_STATES} states and {validation.MAX_MODES} modes "
            "(`paper_repro.validation.MAX_STATES`, `MAX_MODES`") in readme
    assert f"at most {validation.MAX_FILE_BYTES // 2**20} MiB (`MAX_FILE_BYTES`" in readme
    assert f"`|mu| <= {validation.MU_MAX:g}` (`MU_MAX`)" in readme


# --- 6. progress ----------------------------------------------------------------------------------
def test_progress_of_design_by_stage_and_times_rounded(files, monkeypatch, capsys):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "HEARTBEAT", 0.05)
    design(files["obj"].system(), mu=-0.5, rho=1.0, certify=False)
    err = capsys.readouterr().err
    assert "design: " in err and " stages done [" in err and "LMIs" in err
    with progress.stages(total=2, desc="work") as stage:  # a stage is one long call: the bar is redrawn meanwhile
        stage("first")
        time.sleep(0.3)
        stage("second")
        time.sleep(0.3)
    err = capsys.readouterr().err
    assert "work: 0/2 stages done [00:00, first]" in err and "work: 1/2 stages done [00:00, second]" in err
    with progress.progress(total=10.0, desc="simulate", unit="s") as bar:
        bar.update(3.5826000000000002)
        bar.refresh()
    err = capsys.readouterr().err
    assert "3.58/10 s" in err and "3.5826" not in err
    progress.set_quiet(True)
    try:
        design(files["obj"].system(), mu=-0.5, rho=1.0, certify=False)
    finally:
        progress.set_quiet(False)
    assert capsys.readouterr().err == ""


# --- 7. a design on another plant -----------------------------------------------------------------
def test_simulate_on_another_plant_says_the_certificate_is_for_its_own(files, tmp_path, capsys):
    other = tmp_path / "other.toml"
    other.write_text(TWO_CHAINS.replace("[0, 0, 2]", "[0, 0, 3]"))  # A_1[2,3]: 2 -> 3
    code, out, err = cli(["simulate", files["design"], "--plant", other, "--x0", "1,0,0", "--t-final", "3"], capsys)
    assert code == 0, err
    assert f"plant: {other}, not the design's own (||A' - A||_F = 1, ||B' - B||_F = 0" in out
    assert "bounds not claimed" in out and "theorem: NOT covered: the design is certified for its own plant" in out
    wrong = tmp_path / "wrong.toml"
    wrong.write_text("[[modes]]\nA = [[0, 1], [0, 0]]\nB = [[0], [1]]\n")
    code, out, err = cli(["simulate", files["design"], "--plant", wrong, "--x0", "1,0,0", "--t-final", "3"], capsys)
    assert code == 2 and "not the design's shape: n = 2 (design: 3), modes = 1 (design: 2)" in one_line(err)


def test_design_on_a_repaired_file_says_the_design_is_for_it_only(tmp_path, capsys):
    repaired = tmp_path / "repaired.toml"
    repaired.write_text('repaired_from = "plant.toml"\n' + TWO_CHAINS)
    assert SwitchedLinearSystem.from_toml(repaired).repaired_from == "plant.toml"
    code, out, err = cli(["design", repaired, "--mu", "-0.5", "--rho", "1", "--no-certify", "--json",
                          tmp_path / "d.json"], capsys)
    assert code == 0 and "is a repaired system (paper-repro repair of plant.toml)" in out
    assert "--plant plant.toml" in out
    assert any("plant.toml" in note for note in Design.load(tmp_path / "d.json").notes)
