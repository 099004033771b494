"""sympy proofs of the paper's identities, one script per identity.

Each module proves its identity from first principles (it imports sympy, mpmath and the shared
scaffolding :mod:`paper_repro.proofs._common`, nothing else of the package) and runs as a script:
``python -m paper_repro.proofs.<name> [--json]`` exits 0 when every check of the proof holds and 1
otherwise. This folder is the top-level ``proofs/`` of the repository, shipped as the package
``paper_repro.proofs`` (pyproject.toml maps it), because the audit (:mod:`paper_repro.paper.audit.proofs`)
runs them: an installed wheel (and the editable install) has them too. ``make proofs`` runs them all.
"""
