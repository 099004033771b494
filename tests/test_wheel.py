"""The package works when installed: a wheel built from the package's files, installed outside the
repository (``pip install --no-deps --target``), runs the audit of a proof-backed claim and
``paper-repro where`` with no repository file on the path (the interpreter is the test's own, so its
dependencies are there; no network: no build isolation, no dependency resolution)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: A claim whose verdict comes from a sympy proof shipped in the package (paper_repro/proofs/).
PROOF_CLAIM = "paper.lemma_nilpotent"


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """Build the wheel from a copy of what it is built from, install it into a fresh directory, and
    return the environment that runs it from a working directory outside the repository."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "paper_repro", src / "paper_repro", ignore=shutil.ignore_patterns("__pycache__"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input", "-q"]
    subprocess.run(pip + ["wheel", "--no-deps", "--no-build-isolation", "-w", str(base / "dist"), str(src)],
                   check=True, capture_output=True, text=True, timeout=300)
    wheel, = (base / "dist").glob("paper_repro-*.whl")
    subprocess.run(pip + ["install", "--no-deps", "--no-index", "--target", str(base / "site"), str(wheel)],
                   check=True, capture_output=True, text=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.update(PYTHONPATH=str(base / "site"), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    cwd = base / "elsewhere"
    cwd.mkdir()
    return {"env": env, "cwd": cwd, "site": base / "site"}


def run(installed, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], env=installed["env"], cwd=installed["cwd"], capture_output=True,
                          text=True, timeout=300)


def test_the_installed_copy_is_the_one_imported(installed):
    out = run(installed, "-c", "import importlib.util as u, paper_repro; print(paper_repro.__file__); "
                               "print(u.find_spec('paper_repro.proofs.lemma_nilpotent').origin)")
    assert out.returncode == 0, out.stderr
    for line in out.stdout.split():
        assert Path(line).resolve().is_relative_to(installed["site"].resolve()), line


def test_installed_audit_runs_a_proof_backed_claim(installed):
    report = installed["cwd"] / "audit.json"
    out = run(installed, "-m", "paper_repro.cli", "audit", "--only", PROOF_CLAIM, "--json", str(report), "--quiet")
    assert out.returncode == 0, out.stderr
    claim, = json.loads(report.read_text())["claims"]
    assert claim["id"] == PROOF_CLAIM and claim["verdict"] == "holds", claim
    assert claim["evidence"]["proof"]["exit_code"] == 0


def test_installed_where_reads_the_packaged_source(installed):
    out = run(installed, "-m", "paper_repro.cli", "where", "eq:Gh_def")
    assert out.returncode == 0, out.stderr
    assert "\\Gh_\\ds = I_n + \\mu \\Gh_0" in out.stdout
