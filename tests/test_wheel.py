"""The package works when installed: a wheel built from the package's files (paper_repro/ and the
top-level proofs/, which pyproject.toml maps to paper_repro.proofs), installed outside the repository
(``pip install --no-deps --target``), holds every package and the proofs, runs a proof as a module,
the audit of a proof-backed claim and ``paper-repro where`` with no repository file on the path (the
interpreter is the test's own, so its dependencies are there; no network: no build isolation, no
dependency resolution). The editable install the Makefile makes finds the proofs the same way."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: A claim whose verdict comes from a sympy proof shipped in the package (proofs/, as paper_repro.proofs).
PROOF_CLAIM = "paper.lemma_nilpotent"
PROOF = "lemma_nilpotent"


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """Build the wheel from a copy of what it is built from, install it into a fresh directory, and
    return the environment that runs it from a working directory outside the repository."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for folder in ("paper_repro", "proofs"):
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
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
    return {"env": env, "cwd": cwd, "site": base / "site", "wheel": wheel}


def run(installed, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], env=installed["env"], cwd=installed["cwd"], capture_output=True,
                          text=True, timeout=300)


def _packages() -> set[str]:
    """The packages of the repository's folders: paper_repro's subfolders with an __init__.py, and proofs/."""
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "paper_repro").rglob("__init__.py")}
    return found | {"paper_repro.proofs"}


def test_pyproject_lists_every_package():
    listed = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    assert set(listed) == _packages(), "pyproject.toml's [tool.setuptools] packages differ from the folders"


def test_the_wheel_holds_every_package_the_proofs_and_the_source(installed):
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    for package in _packages():
        assert f"{package.replace('.', '/')}/__init__.py" in names, package
    proofs = {p.name for p in (ROOT / "proofs").glob("*.py")}
    assert proofs and {n.rsplit("/", 1)[1] for n in names if n.startswith("paper_repro/proofs/")} == proofs
    assert not any(n.startswith("proofs/") for n in names), "proofs/ must ship as paper_repro.proofs only"
    assert any(n.startswith("paper_repro/paper/data/") and n.endswith(".txt") for n in names)


def test_installed_proof_runs_as_a_module(installed):
    out = run(installed, "-m", f"paper_repro.proofs.{PROOF}", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["holds"] is True


def test_the_editable_install_finds_the_top_level_proofs(tmp_path):
    """The Makefile's install (pip install -e .): from outside the repository, paper_repro.proofs is the
    repository's proofs/ folder."""
    out = subprocess.run([sys.executable, "-c", f"import paper_repro.proofs.{PROOF} as m; print(m.__file__)"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).resolve() == (ROOT / "proofs" / f"{PROOF}.py").resolve()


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
