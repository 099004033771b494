"""Modules loaded at their first use instead of at import.

python-control takes about 1.7 s to import (it imports scipy.signal and matplotlib.pyplot), the
larger part of a command's start-up, and the package needs it only for the numeric controllability
cross-check (:func:`paper_repro.model.controllability`: the audit's reports; a design and a repair
decide controllability by the exact Kalman rank alone, :func:`paper_repro.model.require_controllable`)
and the interop methods (``to_statespace``, ``to_nlsys``, ``to_time_response``, ``from_statespace``):
``design``, ``simulate``, ``repair`` and a design file's load never call it. :func:`lazy_module` is the standard
library's recipe (:class:`importlib.util.LazyLoader`): the module object is created at import, as
by ``import``, and its code runs at the first access to one of its attributes.

cvxpy (about 0.6 s, scipy.stats with it) is loaded the same way: only an LMI solve needs it
(:mod:`paper_repro.synthesis` and two audit modules), not ``simulate``, ``repair`` or a design file's load.
"""

from __future__ import annotations

import importlib.util
import sys
import types

__all__ = ["lazy_module"]


def lazy_module(name: str) -> types.ModuleType:
    """The module ``name``: the loaded one if it is loaded, else one whose code runs at the first
    attribute access.

    Parameters
    ----------
    name : str
        The module's absolute dotted name (e.g. "control", "cvxpy").

    Returns
    -------
    module
        ``sys.modules[name]``: the module itself when already loaded, else a lazy module entered there.

    Raises
    ------
    ModuleNotFoundError
        At once, when ``name`` is not installed.

    Examples
    --------
    >>> lazy_module("json").dumps([1])
    '[1]'
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
