"""The design procedure end to end, and the design file (JSON) a user keeps.

``design(system, mu=..., ...)`` runs the paper's procedure:

1. controllability of every mode (:func:`paper_repro.model.require_controllable`);
2. the homogenization of Theorem 1, item 1: a common G0, Gd = I + mu G0, K0_i, A0_i
   (:func:`paper_repro.homogeneity.homogenize`; eq:homogeneous_eq0, eq:Gh_def, eq:A0_def);
3. the LMIs of Theorem 1 (eq:homogeneous_identitiesf, ``lyapunov="common"``) or Theorem 3
   (eq:MLF_LMI, ``lyapunov="multiple"``) for K_i and P_i (:func:`paper_repro.synthesis.synthesize`),
   verified after the solve and, where possible, certified in exact arithmetic.

``dilation="per-mode"`` goes beyond the paper, for systems with no common G0: each mode gets its
own G0_i, Gd_i, P_i, K_i. Each mode's closed loop is then homogeneous for its own dilation, but
the paper's switching theorems (which need one dilation for all modes) do not cover switching
between them; the design says so in ``notes``.

The resulting control law (eq:u / eq:u_M) is
``u = K0_i x + ||x||_{d,i}^{1+mu} K_i d_i(-ln ||x||_{d,i}) x``, with the norm induced by P_i.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ModelError
from .homogeneity import Homogenization, homogenize
from .model import SwitchedLinearSystem, require_controllable
from .synthesis import GAIN_SLACK
from .tolerances import IDENTITY_RTOL

__all__ = ["ModeDesign", "Design", "design", "SCHEMA"]

SCHEMA = "paper-repro/design/1"


@dataclass(frozen=True, eq=False)
class ModeDesign:
    """Everything about one mode: the plant (A, B, E), its dilation (G0, Gd: the common ones unless
    the dilation is per-mode), Y0, K0, A0 = A + B K0 (eq:A0_def), and the LMI result K, P."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    G0: np.ndarray
    Gd: np.ndarray
    Y0: np.ndarray
    K0: np.ndarray
    A0: np.ndarray
    K: np.ndarray
    P: np.ndarray


@dataclass(frozen=True, eq=False)
class Design:
    """A verified design. ``rho`` is a float (common) or one per mode (multiple / per-mode);
    ``checks`` maps a name to ``{"value": float, "holds": bool, ...}``; ``certified`` says whether
    the exact certificate went through (None when not attempted); ``notes`` are statements a user
    must read (e.g. that the paper's switching theorems do not cover a per-mode dilation)."""

    name: str | None
    mu: float
    lyapunov: str
    dilation: str
    modes: tuple[ModeDesign, ...]
    rho: float | tuple[float, ...]
    checks: dict[str, dict[str, Any]]
    scaling: str = ""
    rho_bracket: tuple[float, float] | None = None
    cond_bound: float | None = None
    solver: str = ""
    certified: bool | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def n(self) -> int:
        return self.modes[0].A.shape[0]

    @property
    def m(self) -> int:
        return self.modes[0].B.shape[1]

    @property
    def verified(self) -> bool:
        return all(c["holds"] for c in self.checks.values())

    def system(self) -> SwitchedLinearSystem:
        return SwitchedLinearSystem.from_arrays(modes=[(md.A, md.B, md.E) for md in self.modes], name=self.name)

    def controller(self, *, law: str = "proof"):
        """The control law eq:u / eq:u_M of this design (:class:`paper_repro.controller.HomogeneousController`)."""
        from .controller import HomogeneousController

        common = self.dilation == "common"
        return HomogeneousController(
            K0=[md.K0 for md in self.modes], K=[md.K for md in self.modes], P=[md.P for md in self.modes],
            Gd=self.modes[0].Gd if common else [md.Gd for md in self.modes], mu=self.mu, law=law,
        )

    # --- JSON -------------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The design file of DESIGN.md (schema paper-repro/design/1), extended with the plant
        matrices per mode (so that ``paper-repro simulate`` needs nothing else) and the provenance
        fields ``dilation``, ``scaling``, ``rho_bracket``, ``cond_bound``, ``solver``, ``certified``,
        ``notes``."""
        lst = lambda M: np.asarray(M, dtype=float).tolist()  # noqa: E731
        common = self.dilation == "common"
        modes = []
        for md in self.modes:
            entry = {"A": lst(md.A), "B": lst(md.B), "E": lst(md.E)}
            if not common:
                entry.update(G0=lst(md.G0), Gd=lst(md.Gd))
            entry.update(Y0=lst(md.Y0), K0=lst(md.K0), A0=lst(md.A0), K=lst(md.K), P=lst(md.P))
            modes.append(entry)
        return {
            "schema": SCHEMA,
            "system": {"name": self.name, "n": self.n, "m": self.m, "modes": len(self.modes)},
            "mu": self.mu,
            "rho": list(self.rho) if isinstance(self.rho, tuple) else self.rho,
            "lyapunov": self.lyapunov,
            "dilation": self.dilation,
            "G0": lst(self.modes[0].G0) if common else None,
            "Gd": lst(self.modes[0].Gd) if common else None,
            "modes": modes,
            "checks": {k: _jsonable(v) for k, v in self.checks.items()},
            "scaling": self.scaling,
            "rho_bracket": list(self.rho_bracket) if self.rho_bracket else None,
            "cond_bound": self.cond_bound,
            "solver": self.solver,
            "certified": self.certified,
            "notes": list(self.notes),
        }

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_json(), indent=1) + "\n")

    @classmethod
    def from_json(cls, data: Any, *, source: str = "design") -> "Design":
        """Read a design file; ModelError naming the field when it is malformed."""
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            raise ModelError(f"{source}: not a design file (expected \"schema\": \"{SCHEMA}\")")
        try:
            mu = float(data["mu"])
            common = data.get("dilation", "common") == "common"
            n, m = int(data["system"]["n"]), int(data["system"]["m"])
            modes = []
            for i, entry in enumerate(data["modes"]):
                get = lambda key, shape, e=entry, i=i: _matrix(e[key], shape, f"{source}: modes[{i + 1}].{key}")  # noqa: E731
                G0 = _matrix(data["G0"], (n, n), f"{source}: G0") if common else get("G0", (n, n))
                Gd = _matrix(data["Gd"], (n, n), f"{source}: Gd") if common else get("Gd", (n, n))
                A, B = get("A", (n, n)), get("B", (n, m))
                E = _matrix(entry["E"], (n, None), f"{source}: modes[{i + 1}].E")
                modes.append(ModeDesign(A=A, B=B, E=E, G0=G0, Gd=Gd, Y0=get("Y0", (m, n)), K0=get("K0", (m, n)),
                                        A0=get("A0", (n, n)), K=get("K", (m, n)), P=get("P", (n, n))))
            if not modes:
                raise ModelError(f"{source}: no modes")
            rho = data["rho"]
            rho = tuple(float(r) for r in rho) if isinstance(rho, list) else float(rho)
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, ModelError):
                raise
            raise ModelError(f"{source}: malformed design file ({type(exc).__name__}: {exc})") from None
        return cls(
            name=data["system"].get("name"), mu=mu, lyapunov=str(data.get("lyapunov", "common")),
            dilation="common" if common else "per-mode", modes=tuple(modes), rho=rho,
            checks=dict(data.get("checks", {})), scaling=str(data.get("scaling", "")),
            rho_bracket=tuple(data["rho_bracket"]) if data.get("rho_bracket") else None,
            cond_bound=data.get("cond_bound"), solver=str(data.get("solver", "")), certified=data.get("certified"),
            notes=tuple(data.get("notes", ())),
        )

    @classmethod
    def load(cls, path: str | Path) -> "Design":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"cannot read design file {path}: {exc}") from None
        except json.JSONDecodeError as exc:
            raise ModelError(f"{path}: not valid JSON: {exc}") from None
        return cls.from_json(data, source=str(path))


def _matrix(value: Any, shape: tuple[int, int | None], where: str) -> np.ndarray:
    try:
        M = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{where}: not a numeric matrix") from None
    if M.ndim != 2 or M.shape[0] != shape[0] or (shape[1] is not None and M.shape[1] != shape[1]):
        raise ModelError(f"{where}: expected shape {shape}, got {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ModelError(f"{where}: non-finite entries")
    return M


def _jsonable(check: Any) -> dict[str, Any]:
    """A check as JSON: dataclasses with value/holds (and optional tolerance/description) or dicts."""
    if isinstance(check, dict):
        return check
    out = {"value": float(check.value), "holds": bool(check.holds)}
    for key in ("tolerance", "description"):
        if hasattr(check, key):
            out[key] = getattr(check, key)
    return out


#: Design-file check names of the fields of homogeneity.IdentityResiduals.
_RESIDUAL_CHECK_NAMES = {"commutator": "identity_commutator", "Gd_B": "identity_Gd_B", "nilpotency": "nilpotent_A0"}


def _residual_checks(h: Homogenization, j: int, mode: int) -> dict[str, dict[str, Any]]:
    """The residuals of eq:homogeneous_identities and Lemma lem:Matrix for entry j of h as design-file
    checks, labelled as ``mode``."""
    tol = IDENTITY_RTOL
    return {f"{_RESIDUAL_CHECK_NAMES[name]}_mode{mode + 1}": {"value": v, "holds": v <= tol, "tolerance": tol,
                                                             "description": d}
            for name, v, d in h.residuals[j].rows()}


def design(
    system: SwitchedLinearSystem,
    *,
    mu: float,
    rho: float | None = None,
    maximize_rho: bool = False,
    lyapunov: str = "common",
    dilation: str = "common",
    cond_bound: float | None = None,
    certify: bool = True,
    gain_slack: float | None = GAIN_SLACK,
) -> Design:
    """Design the homogeneous controller eq:u (``lyapunov="common"``, Theorem 1) or eq:u_M
    (``lyapunov="multiple"``, Theorem 3) for ``system`` at degree ``mu``.

    Exactly one of ``rho`` (> 0) and ``maximize_rho=True`` is given; ``cond_bound`` bounds
    cond(X) when rho is maximized (default: :mod:`paper_repro.synthesis`'s). ``gain_slack``: the
    factor on cond(X) the gain stage may spend on smaller gains (None: best-conditioned X only;
    :mod:`paper_repro.synthesis`, "Gains"). Raises
    UncontrollableModeError (exit 2), NoCommonDilationError / MuNotAdmissibleError /
    LMIInfeasibleError (exit 3) or SolverError; a returned design has passed verification.
    """
    from . import synthesis

    if lyapunov not in ("common", "multiple"):
        raise ModelError(f"lyapunov must be 'common' or 'multiple', got {lyapunov!r}")
    if dilation not in ("common", "per-mode"):
        raise ModelError(f"dilation must be 'common' or 'per-mode', got {dilation!r}")
    if (rho is None) == (not maximize_rho):
        raise ModelError("give exactly one of rho and maximize_rho")
    if rho is not None and not (np.isfinite(rho) and rho > 0):
        raise ModelError(f"rho must be a positive finite number, got {rho}")
    require_controllable(system)
    kwargs = dict(rho=rho, maximize_rho=maximize_rho, certify=certify, gain_slack=gain_slack)
    if cond_bound is not None:
        kwargs["cond_bound"] = cond_bound
    notes: list[str] = []
    if dilation == "common":
        h = homogenize(system, mu=mu)
        homs = [h]
        lmis = [synthesis.synthesize(A0=list(h.A0), B=list(system.B), Gd=h.Gd, lyapunov=lyapunov, **kwargs)]
    else:
        homs = [homogenize(SwitchedLinearSystem(modes=(md,)), mu=mu) for md in system.modes]
        lmis = [synthesis.synthesize(A0=[h.A0[0]], B=[md.B], Gd=h.Gd, lyapunov="common", **kwargs)
                for h, md in zip(homs, system.modes)]
        lyapunov = "multiple"
        notes.append(
            "per-mode dilation (beyond the paper): each mode's closed loop is homogeneous for its own Gd_i, "
            "but Theorems 1 and 3 assume one dilation for all modes, so they do not cover switching between "
            "these modes; stability under switching is not guaranteed by the paper."
        )
    # parts[i] = (homogenization, LMI result, index of mode i inside both)
    parts = [(homs[0], lmis[0], i) for i in range(system.N)] if dilation == "common" else \
        [(homs[i], lmis[i], 0) for i in range(system.N)]
    checks: dict[str, Any] = {}
    for i, (h, lmi, j) in enumerate(parts):
        checks.update(_residual_checks(h, j, i))
    for i, lmi in enumerate(lmis):
        tag = "" if len(lmis) == 1 else f"mode{i + 1}."
        checks.update({tag + k: _jsonable(v) for k, v in lmi.checks.items()})
    modes = tuple(ModeDesign(A=md.A, B=md.B, E=md.E, G0=h.G0, Gd=h.Gd, Y0=h.Y0[j], K0=h.K0[j], A0=h.A0[j],
                             K=lmi.K[j], P=lmi.P[j]) for md, (h, lmi, j) in zip(system.modes, parts))
    certs = [getattr(lmi, "certificate", None) for lmi in lmis]
    certified = None if not certify or any(c is None for c in certs) else all(bool(c.certified) for c in certs)
    if len(lmis) == 1:
        rho_out = lmis[0].rho if np.isscalar(lmis[0].rho) else tuple(float(r) for r in lmis[0].rho)
    else:
        rho_out = tuple(float(np.atleast_1d(lmi.rho)[0]) for lmi in lmis)
    return Design(
        name=system.name, mu=float(mu), lyapunov=lyapunov, dilation=dilation,
        modes=modes, rho=rho_out, checks=checks, scaling=lmis[0].scaling,
        rho_bracket=tuple(lmis[0].rho_bracket) if len(lmis) == 1 and lmis[0].rho_bracket else None,
        cond_bound=lmis[0].cond_bound, solver=", ".join(sorted({l.solver for l in lmis})), certified=certified,
        notes=tuple(notes),
    )
