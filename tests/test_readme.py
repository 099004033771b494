"""The README is part of the product: its commands run as printed and its quoted verdicts are current."""

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

from paper_repro.model import SwitchedLinearSystem

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _section(title: str) -> str:
    start = README.index(f"## {title}")
    end = README.find("\n## ", start + 1)
    return README[start:end if end != -1 else None]


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_readme_opens_with_the_two_commands():
    first = _blocks(README, "sh")[0]
    assert first.split() == ["make", "figures", "make", "test"]
    assert README.index("```sh") < README.index("\n## ")


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^\s*(exec\s+)?make test\s*$", ci, flags=re.M), ci


def test_design_section_toml_is_the_example_file():
    block = _blocks(_section("Design a controller for your own switched system"), "toml")[0]
    printed = SwitchedLinearSystem.from_mapping(tomllib.loads(block))
    shipped = SwitchedLinearSystem.from_toml(ROOT / "examples" / "chain3.toml")
    assert printed.name == shipped.name and printed.N == shipped.N
    for a, b in zip(printed.modes, shipped.modes):
        assert a.A_exact == b.A_exact and a.B_exact == b.B_exact


#: A README shell line this runner executes: a command, optionally ``|| echo "exit status $?"``, then
#: optionally a comment. Anything else (a pipe, a redirection, a variable) is refused, not interpreted.
_ON_FAILURE = ["||", "echo", "exit status $?"]


def _run_block(block: str, capsys) -> tuple[str, str]:
    """Run a README ``sh`` block as ``bash -e`` would, in this process: each line's ``paper-repro``
    command through :func:`paper_repro.cli.main` (what the ``paper-repro`` entry point calls); a
    failing command ends the block (a test failure) unless the line goes on with ``|| echo "exit
    status $?"``, which prints that line. The block's (stdout, stderr)."""
    from paper_repro.cli import main

    out, err = [], []
    for line in block.strip().splitlines():
        words = shlex.split(line, comments=True)
        command, on_failure = (words[:-3], words[-3:]) if words[-3:] == _ON_FAILURE else (words, None)
        assert command[0] == "paper-repro" and not {"|", "||", "&&", ";", ">", "<"} & set(command), line
        code = main(command[1:])
        captured = capsys.readouterr()
        out.append(captured.out)
        err.append(captured.err)
        if code != 0:
            assert on_failure, (line, code, captured.out, captured.err)
            out.append(f"exit status {code}\n")
    return "".join(out), "".join(err)


def test_design_section_commands_run_as_printed(tmp_path, monkeypatch, capsys):
    """Every command of the section, in order, in a scratch folder. One block (the inadmissible mu)
    runs as printed through ``bash -e`` and the ``paper-repro`` entry point; the others run their
    commands here, through the function that entry point calls (:func:`_run_block`): a process per
    command cost ~26 s of CPU, mostly the imports of numpy, scipy, sympy, numba and cvxpy, again
    for each of the ten."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (tmp_path / "figures").mkdir()
    shutil.copy(ROOT / "figures" / "ex1_corrected.toml", tmp_path / "figures")
    blocks = _blocks(_section("Design a controller for your own switched system"), "sh")
    assert len(blocks) == 6
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               MPLBACKEND="Agg")
    shell = subprocess.run(["bash", "-e", "-c", blocks[1]], cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=300)
    assert shell.returncode == 0 and "Traceback" not in shell.stderr, (blocks[1], shell.stdout, shell.stderr)
    monkeypatch.chdir(tmp_path)
    outputs = [(shell.stdout, shell.stderr) if i == 1 else _run_block(block, capsys) for i, block in enumerate(blocks)]
    stdout, stderr = (list(streams) for streams in zip(*outputs))
    for block, err in zip(blocks, stderr):
        assert "Traceback" not in err, (block, err)
    assert "exact certificate: certified" in stdout[0]
    # the inadmissible mu: exit status 3 with the admissible interval on one line
    assert "exit status 3" in stdout[1]
    assert len(stderr[1].strip().splitlines()) == 1 and "1/2" in stderr[1]
    assert "stop reason: settled" in stdout[2]
    assert re.search(r"\(eq:finite_time_stability\), allowing [^:]* for the integration tolerance: within the bound",
                     stdout[2])
    # the dwell-time tutorial: the fast signal is outside Theorem 3, the slow one inside
    summaries = [line for line in stdout[3].splitlines() if line.startswith("summary:")]
    assert len(summaries) == 2 and "theorem: NOT covered by Theorem 3" in summaries[0]
    assert "theorem: covered by Theorem 3" in summaries[1]
    # no common G0: design exits 3 pointing to repair; the repaired system designs, certified
    assert "exit status 3" in stdout[4] and "paper-repro repair" in stderr[4]
    assert "distance ||(A_1' - A_1, ..., A_N' - A_N)||_F = 1.33434" in stdout[4]
    assert "exact certificate: certified" in stdout[4].split("wrote example1_repaired.toml")[1]
    # the corrected Example 1 at the paper's rho = 2: solved in solver coordinates, certified
    assert "solved in solver coordinates" in stdout[5] and "exact certificate: certified" in stdout[5]
    data = np.genfromtxt(tmp_path / "run.csv", delimiter=",", names=True)
    assert data.dtype.names == ("t", "sigma", "x1", "x2", "x3", "u1", "V")
    assert set(np.unique(data["sigma"]).astype(int)) <= {1, 2}


def test_quoted_verdicts_match_the_audit(audit_report):
    """Against the session's fresh audit (tests/conftest.py), not the committed audit.json."""
    quoted = re.findall(r"`((?:ex\d|paper)\.[A-Za-z0-9_]+)`: \*\*(holds|fails|ambiguous|not-checkable)\*\*", README)
    assert len(quoted) >= 8
    verdicts = {c.id: c.verdict for c in audit_report.claims}
    for claim_id, verdict in quoted:
        assert verdicts.get(claim_id) == verdict, f"README quotes {claim_id}: {verdict}, audit says {verdicts.get(claim_id)}"


def test_findings_list_is_what_a_fresh_audit_renders(audit_report):
    """The README's list "What the audit finds" is render.readme_findings of the session's fresh audit
    (`make audit` rewrites it)."""
    from paper_repro.paper.audit import render

    start, end = README.find(render.README_BEGIN), README.find(render.README_END)
    assert 0 <= start < end, "README lacks the generated findings block"
    assert README[start:end + len(render.README_END)] == render.readme_findings(audit_report), \
        "stale findings list: run `make audit`"
    assert start > README.index("## What the audit finds")
