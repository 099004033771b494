"""The session's one ``make figures``, as a process of its own: ``python tests/session_run.py FOLDER``.

Started by tests/conftest.py at the start of the session, so that it runs while the rest of the suite
does. It writes the figures to FOLDER/figures, AUDIT.md and a copy of README.md (its findings list
rewritten) to FOLDER, and FOLDER/proofs.json: the JSON of every proof script of proofs/ as the audit
computed it (:func:`paper_repro.paper.audit.proofs.run_proof`, read from the run's memo: no proof runs
twice), for tests/test_proofs.py, and FOLDER/corrected.pickle: the corrected examples' designs, the
Example 1 batch and the dwell-time analysis the run computed (from its memo too), for
tests/test_corrected.py (computing them again there took ~6 s of CPU); then FOLDER/done. On an
error, FOLDER/failed with the traceback (and exit 1). Its log (stdout and stderr) is FOLDER/log.txt.
The caller holds a lock for it (see conftest.py).

It computes with half of :data:`paper_repro.paper.pool.WORKERS` worker processes (at least one: on 2
cores it computes in this process), at a higher scheduling priority than the tests (conftest.py
lowers theirs): it is the suite's longest chain, and the tests fill the cores around it. On 2 cores,
worker processes of its own would only add their start-up and contention (~20 s of CPU). Where a
task ran never changes a result (:mod:`paper_repro.paper.pool`): the committed artifacts, which
``make figures`` writes with a worker per core, are compared with what this run writes.
"""

from __future__ import annotations

import json
import pickle
import shutil
import sys
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def make_figures(folder: Path) -> None:
    """``make figures`` into ``folder`` (the figures in folder/figures, AUDIT.md, README.md beside)."""
    from paper_repro.paper import figures

    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "README.md", folder / "README.md")
    figures.make_all(outdir=folder / "figures", audit_markdown=folder / "AUDIT.md", readme=folder / "README.md")


def write_proofs(folder: Path) -> None:
    """FOLDER/proofs.json: {script: its ``--json`` output with ``exit_code``} for every script of proofs/."""
    from paper_repro.paper import pool
    from paper_repro.paper.audit.proofs import run_proof

    scripts = sorted(p.stem for p in (ROOT / "proofs").glob("[!_]*.py"))
    outputs = {script: pool.result(run_proof, script) for script in scripts}  # the audit's, memoized
    (folder / "proofs.json").write_text(json.dumps(outputs, indent=1), encoding="utf-8")


def write_corrected(folder: Path) -> None:
    """FOLDER/corrected.pickle: {"design": {k: corrected_design(k)}, "ex1_batch": ..., "dwell_analysis": ...}."""
    from paper_repro.paper import corrected, corrected_runs

    objects = {"design": {k: corrected.corrected_design(k) for k in (1, 2)}, "ex1_batch": corrected_runs.ex1_batch(),
               "dwell_analysis": corrected.dwell_analysis()}  # the run's, memoized
    (folder / "corrected.pickle").write_bytes(pickle.dumps(objects))


def main(folder: Path) -> int:
    from paper_repro.paper import pool

    pool.WORKERS = max(1, pool.WORKERS // 2)  # see the module docstring
    try:
        make_figures(folder)
        write_proofs(folder)
        write_corrected(folder)
    except BaseException:  # noqa: BLE001 - reported to the tests that wait for the run, whatever it was
        (folder / "failed").write_text(traceback.format_exc(), encoding="utf-8")
        return 1
    (folder / "done").touch()
    return 0


if __name__ == "__main__":  # guarded: the pool's forkserver imports the main script in its workers
    sys.exit(main(Path(sys.argv[1])))
