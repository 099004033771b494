"""The audit's claim ids, read from the claim modules' source without importing them, for
``paper-repro audit --list`` and the check of ``--only`` (importing the audit loads the numerics:
~2 s; this scan ~30 ms).

A claim is registered by a decorator of :mod:`.audit.registry` (``claim``, ``example_claim``) or
:mod:`.audit.proofs` (``proof_claim``) on a module-level function of a module of
``CLAIM_MODULES``, its id (or, for ``example_claim``, its name) the decorator's first argument, a
string literal: the scan reads exactly those, in the order the modules are imported and the
functions defined, which is the order of registration. :func:`order` is the one ordering rule of
the claims (``ex1.*``, ``ex2.*``, ``paper.*``), used by the registry too; tests/test_audit.py checks
that the scan gives the registry's ids.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
from pathlib import Path

__all__ = ["EXAMPLES", "DECORATORS", "order", "scan"]

#: The examples of Sec. V: ``example_claim(name)`` registers ``ex1.<name>`` and ``ex2.<name>``.
EXAMPLES = (1, 2)
#: The registering decorators: whether the first argument is an example claim's name (else an id).
DECORATORS = {"claim": False, "proof_claim": False, "example_claim": True}


def order(ids: list[str]) -> list[str]:
    """``ids`` (in registration order) in the audit's order: ``ex1.*``, ``ex2.*``, then the rest,
    each group in registration order.

    Parameters
    ----------
    ids : list of str
        Claim ids, the group being the part before the first dot.

    Returns
    -------
    list of str
        A new list (a stable sort).
    """
    group = {f"ex{k}": i for i, k in enumerate(EXAMPLES)}
    return sorted(ids, key=lambda i: group.get(i.split(".", 1)[0], len(group)))  # stable


def _audit_folder() -> Path:
    # find_spec imports the parent package paper_repro.paper (a docstring), not the audit
    return Path(importlib.util.find_spec("paper_repro.paper.audit").origin).parent


def _constant(tree: ast.Module, name: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise LookupError(f"{name} is not assigned a literal in the module")


def _registered(tree: ast.Module) -> list[str]:
    """The ids the module-level decorated functions of ``tree`` register, in definition order."""
    out = []
    for node in tree.body:
        for deco in getattr(node, "decorator_list", ()):
            if isinstance(deco, ast.Call) and isinstance(deco.func, ast.Name) and deco.func.id in DECORATORS:
                first = ast.literal_eval(deco.args[0])
                out += [f"ex{k}.{first}" for k in EXAMPLES] if DECORATORS[deco.func.id] else [first]
    return out


@functools.cache
def scan() -> tuple[str, ...]:
    """Every claim id, in the audit's order (what ``paper_repro.paper.audit.claim_ids()`` returns).

    Returns
    -------
    tuple of str
        Read (once per process) from the sources of the audit's ``CLAIM_MODULES``, without importing them.

    Raises
    ------
    LookupError
        The audit's ``__init__.py`` does not assign ``CLAIM_MODULES`` a literal.
    """
    folder = _audit_folder()
    modules = _constant(ast.parse((folder / "__init__.py").read_text(encoding="utf-8")), "CLAIM_MODULES")
    ids: list[str] = []
    for name in modules:
        ids += _registered(ast.parse((folder / f"{name}.py").read_text(encoding="utf-8")))
    return tuple(order(ids))
