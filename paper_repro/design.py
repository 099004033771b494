"""The design procedure end to end, and the design file (JSON) a user keeps.

``design(system, mu=..., ...)`` runs the paper's procedure:

1. controllability of every mode (:func:`paper_repro.model.require_controllable`);
2. the homogenization of Theorem 1, item 1: a common G0, Gd = I + mu G0, K0_i, A0_i
   (:func:`paper_repro.homogeneity.homogenize`; eq:homogeneous_eq0, eq:Gh_def, eq:A0_def);
3. the LMIs of Theorem 1 (eq:homogeneous_identitiesf, ``lyapunov="common"``) or Theorem 3
   (eq:MLF_LMI, ``lyapunov="multiple"``) for K_i and P_i (:func:`paper_repro.synthesis.synthesize`),
   verified after the solve and, where possible, certified in exact arithmetic;
4. for ``lyapunov="multiple"``, the dwell times Theorem 3 requires (:mod:`paper_repro.dwell_requirements`).

``dilation="per-mode"`` goes beyond the paper, for systems with no common G0: each mode gets its
own G0_i, Gd_i, P_i, K_i. Each mode's closed loop is then homogeneous for its own dilation, but
the paper's switching theorems (which need one dilation for all modes) do not cover switching
between them; the design says so in ``notes``.

The resulting control law (eq:u / eq:u_M) is
``u = K0_i x + ||x||_{d,i}^{1+mu} K_i d_i(-ln ||x||_{d,i}) x``, with the norm induced by P_i.

A design file is re-verified when it is loaded (:meth:`Design.load`): the identities, the
relations between its matrices and the LMIs are recomputed from its matrices, never read from its
``checks``; a file that fails is refused (:class:`~paper_repro.errors.DesignVerificationError`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

from . import closed_loop, dwell_requirements, input_files, outputs, runtime_checks, validation, verification
from . import coordinates as _coordinates
from .controller import HomogeneousController
from .errors import DesignVerificationError, ModelError, MuNotAdmissibleError
from .certificate import certify
from .homogeneity import Homogenization, IdentityResiduals, exact_rational, homogenize, identity_residuals
from .model import Mode, SwitchedLinearSystem, require_controllable
from .progress import stages
from .synthesis import GAIN_SLACK, certificate_reason, synthesize
from .tolerances import IDENTITY_RTOL
from .lazy import lazy_module

control = lazy_module("control")  # loaded at its first use (paper_repro.lazy: 1.7 s of start-up)

__all__ = ["ModeDesign", "Design", "design", "SCHEMA", "MU_MIN"]

SCHEMA = input_files.DESIGN_SCHEMA
#: The theorems cover mu >= -1 (Theorem 1: finite time for mu in [-1, 0)); for mu < -1 the law
#: eq:u grows like ||x||_d^{1+mu} -> inf as x -> 0.
MU_MIN = -1.0


@dataclass(frozen=True, eq=False)
class ModeDesign:
    """Everything about one mode: the plant ``plant`` (a :class:`~paper_repro.model.Mode`: A, B, E),
    its dilation (G0, Gd: the common ones unless the dilation is per-mode), Y0, K0,
    A0 = A + B K0 (eq:A0_def), and the LMI result K, P."""

    plant: Mode
    G0: np.ndarray
    Gd: np.ndarray
    Y0: np.ndarray
    K0: np.ndarray
    A0: np.ndarray
    K: np.ndarray
    P: np.ndarray

    @property
    def A(self) -> np.ndarray:
        return self.plant.A

    @property
    def B(self) -> np.ndarray:
        return self.plant.B

    @property
    def E(self) -> np.ndarray:
        return self.plant.E


@dataclass(frozen=True, eq=False)
class Design:
    """A verified design. ``rho`` is a float (common) or one per mode (multiple / per-mode);
    ``checks`` maps a name to ``{"value": float, "holds": bool, ...}``; ``certified`` says whether
    the exact certificate went through (None when not attempted) and ``certificate_note`` why not;
    ``notes`` are statements a user must read (e.g. that the paper's switching theorems do not cover
    a per-mode dilation); ``dwell_time`` the dwell-time requirements of a multiple-Lyapunov design
    (:class:`~paper_repro.dwell_requirements.DwellRequirements`); ``reverified`` is None for a design made in
    this process, True for a file re-verified on load, False for one loaded with ``verify=False``
    (an *unverified design*); ``coordinates`` the solver coordinates x_s = T x a design was solved
    and is float-verified in (:mod:`paper_repro.coordinates`), None for the user's."""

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
    certificate_note: str | None = None
    dwell_time: dwell_requirements.DwellRequirements | None = None
    reverified: bool | None = None
    norm_margin_bound: tuple[float, ...] = ()
    coordinates: _coordinates.Record | None = None

    @property
    def n(self) -> int:
        return self.modes[0].A.shape[0]

    @property
    def m(self) -> int:
        return self.modes[0].B.shape[1]

    @property
    def norm_margin(self) -> tuple[float, ...]:
        """Per mode lambda_min(P Gd + Gd^T P, P), the generalized eigenvalue that bounds the rates of
        the canonical norm (``hnorm``: -dF/ds >= lambda_min / 2): where it is tiny, errors in d(s)x
        are amplified ~2 / lambda_min times in ln ||x||_d (:mod:`paper_repro.synthesis`, "The
        norm's margin"). ``norm_margin_bound``: the beta the synthesis imposed (empty for a file
        that does not say)."""
        c = self.coordinates  # congruence-invariant: computed where P is well conditioned
        pairs = [(md.P, md.Gd) for md in self.modes] if c is None else [(c.P, c.Gd)] * len(self.modes)
        return tuple(float(scipy.linalg.eigh(P @ G + G.T @ P, P, eigvals_only=True)[0]) for P, G in pairs)

    @property
    def verified(self) -> bool:
        return all(c["holds"] for c in self.checks.values())

    def system(self) -> SwitchedLinearSystem:
        """The plant eq:switched_linear this design is for: a :class:`SwitchedLinearSystem` with the
        design's (A_i, B_i, E_i) and name.

        Returns
        -------
        SwitchedLinearSystem
        """
        return SwitchedLinearSystem(modes=tuple(md.plant for md in self.modes), name=self.name)

    def controller(self, *, law: str = "proof"):
        """The control law eq:u / eq:u_M of this design (:class:`paper_repro.controller.HomogeneousController`).

        Parameters
        ----------
        law : {"proof", "literal"}
            d(-ln ||x||_d) as the proof needs (default) or d(-ln ||x||) as printed.

        Returns
        -------
        HomogeneousController
        """
        common = self.dilation == "common"
        c = self.coordinates
        form = None if c is None else c.form(Gd_user=self.modes[0].Gd)
        return HomogeneousController(
            K0=[md.K0 for md in self.modes], K=[md.K for md in self.modes], P=[md.P for md in self.modes],
            Gd=self.modes[0].Gd if common else [md.Gd for md in self.modes], mu=self.mu, law=law,
            solver=None if form is None else (form, list(c.K)),
        )

    def to_statespace(self) -> tuple[control.StateSpace, ...]:
        """Per mode the closed loop of the linear part of the law, ``StateSpace(A0_i, B_i, I, 0)``
        with A0_i = A_i + B_i K0_i (eq:A0_def): python-control objects (e.g. ``control.poles``; A0_i
        is nilpotent, Lemma lem:Matrix, so its poles are 0). In python-control's convention u = -K x
        the gain of this linear part is -K0_i: ``A_i - B_i (-K0_i) = A0_i``.

        Returns
        -------
        tuple of control.StateSpace
            N systems with n states, m inputs and the n states as outputs.
        """
        n = self.n
        return tuple(control.ss(md.A0, md.B, np.eye(n), np.zeros((n, self.m))) for md in self.modes)

    def to_nlsys(self, *, law: str = "proof", name: str | None = None):
        """The control law eq:u / eq:u_M as a static python-control ``NonlinearIOSystem``: inputs
        ``x[0..n-1]`` and ``sigma`` (the mode, 0-based), outputs ``u[0..m-1]``
        (:func:`paper_repro.closed_loop.controller_nlsys`), for ``control.interconnect`` with a plant
        whose outputs are named ``x[i]`` and inputs ``u[j]``. u is the paper's u = K0 x + ...
        (no sign change: the law is the system, not a gain of python-control's u = -K x).

        Parameters
        ----------
        law : {"proof", "literal"}
            As for :meth:`controller`.
        name : str, optional
            The system's name.

        Returns
        -------
        control.NonlinearIOSystem
        """
        return closed_loop.controller_nlsys(self.controller(law=law), n=self.n, m=self.m, n_modes=len(self.modes),
                                            name=name)

    def closed_loop_nlsys(self, signal=None, *, law: str = "proof", plant: SwitchedLinearSystem | None = None,
                          name: str | None = None):
        """The switched closed loop of this design (on its own plant, or on ``plant`` of the same shape)
        under the time-based switching ``signal`` as a python-control ``NonlinearIOSystem``: states
        x (n), inputs ``w`` (the disturbance, p), outputs x and u
        (:func:`paper_repro.closed_loop.closed_loop_nlsys`), so ``control.input_output_response(sys,
        T, 0, x0)`` integrates it.

        Parameters
        ----------
        signal : TimeSwitching, optional
            The switching signal (:mod:`paper_repro.signals`).
        law : {"proof", "literal"}
            As for :meth:`controller`.
        plant : SwitchedLinearSystem, optional
            Another plant of the same n, m, N and p (default: the design's own).
        name : str, optional
            The system's name.

        Returns
        -------
        control.NonlinearIOSystem
        """
        return closed_loop.closed_loop_nlsys(self.system() if plant is None else plant, self.controller(law=law),
                                             signal, name=name)

    # --- JSON -------------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The design file (schema paper-repro/design/1), extended with the plant matrices per mode
        (so that ``paper-repro simulate`` needs nothing else), the provenance fields ``dilation``,
        ``scaling``, ``rho_bracket``, ``cond_bound``, ``solver``, ``certified``, ``certificate_note``,
        ``notes``, and for a multiple-Lyapunov design ``dwell_time``.

        Returns
        -------
        dict
            JSON-serializable (docs/contracts.md, "Design file").
        """
        lst = lambda M: np.asarray(M, dtype=float).tolist()  # noqa: E731
        common = self.dilation == "common"
        modes = []
        for md in self.modes:
            entry = {"A": lst(md.A), "B": lst(md.B), "E": lst(md.E)}
            if not common:
                entry.update(G0=lst(md.G0), Gd=lst(md.Gd))
            entry.update(Y0=lst(md.Y0), K0=lst(md.K0), A0=lst(md.A0), K=lst(md.K), P=lst(md.P))
            modes.append(entry)
        out = {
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
            "certificate_note": self.certificate_note,
            "notes": list(self.notes),
            "norm_margin": {"lambda_min": list(self.norm_margin), "bound": list(self.norm_margin_bound) or None},
            "coordinates": None if self.coordinates is None else self.coordinates.to_json(),
        }
        if self.dwell_time is not None:
            out["dwell_time"] = self.dwell_time.to_json()
        return out

    def save(self, path: str | Path) -> None:
        """Write the design file (JSON, :meth:`to_json`) to ``path``, atomically (the complete file or
        none: :mod:`paper_repro.outputs`); ModelError (exit 2) naming the path when it cannot be
        written (missing folder, a directory, a device, no permission, a read-only file system).

        Parameters
        ----------
        path : str or Path
            The file to write.

        Raises
        ------
        ModelError
            The path cannot be written.
        """
        input_files.output_path(path, name="design file")
        outputs.write_text(path, json.dumps(self.to_json(), indent=1) + "\n", name="design file")

    @classmethod
    def from_json(cls, data: Any, *, source: str = "design", verify: bool = True) -> "Design":
        """A design from its JSON form. The fields are checked (:func:`paper_repro.input_files.design_fields`:
        ModelError, exit 2, naming the field) and, with ``verify`` (default), the design is
        re-verified from its matrices (:func:`reverify`: DesignVerificationError, exit 3, naming the
        first failing check); ``verify=False`` gives an *unverified design* (``reverified`` False).

        Parameters
        ----------
        data : mapping
            The parsed design file.
        source : str
            Where it came from, for the messages.
        verify : bool
            Re-verify the design (default).

        Returns
        -------
        Design

        Raises
        ------
        ModelError
            A missing or malformed field (exit 2).
        DesignVerificationError
            With ``verify``, a failing check (exit 3).
        """
        f = input_files.design_fields(data, source=source)
        return cls._from_fields(f, data, source=source, verify=verify)

    @classmethod
    def load(cls, path: str | Path, *, verify: bool = True) -> "Design":
        """Read a design file written by :meth:`save` (or ``paper-repro design --json``) and, with
        ``verify`` (default), re-verify it (:meth:`from_json`). Raises ModelError (unreadable or
        malformed file, a schema version other than paper-repro/design/1) or
        DesignVerificationError (the file's matrices do not form a valid design).

        Parameters
        ----------
        path : str or Path
            The design file.
        verify : bool
            Re-verify the design (default).

        Returns
        -------
        Design

        Raises
        ------
        ModelError
            An unreadable or malformed file, or another schema version (exit 2).
        DesignVerificationError
            With ``verify``, the file's matrices do not form a valid design (exit 3).
        """
        f = input_files.read_design_file(path)
        return cls._from_fields(f, f["json"], source=str(path), verify=verify)

    @classmethod
    def _from_fields(cls, f: dict[str, Any], data: dict[str, Any], *, source: str, verify: bool) -> "Design":
        modes = []
        for i, md in enumerate(f["modes"]):
            plant = Mode.from_matrices(A=md["A"], B=md["B"], E=md["E"], index=i)
            modes.append(ModeDesign(plant=plant, **{k: md[k] for k in ("G0", "Gd", "Y0", "K0", "A0", "K", "P")}))
        dwell = data.get("dwell_time")
        d = cls(
            name=f["name"], mu=f["mu"], lyapunov=f["lyapunov"], dilation=f["dilation"], modes=tuple(modes),
            rho=tuple(f["rhos"]) if isinstance(f["rho"], list) else float(f["rhos"][0]), **f["extras"],
            norm_margin_bound=_norm_margin_bound(data, len(modes), source=source),
            coordinates=_coordinates.Record.from_json(data.get("coordinates"), n=f["n"], m=f["m"], N=len(modes),
                                                      source=source),
            dwell_time=None if dwell is None else dwell_requirements.DwellRequirements.from_json(dwell, source=source),
            reverified=False,
        )
        return reverify(d, source=source) if verify else d


def _norm_margin_bound(data: dict[str, Any], n_modes: int, *, source: str) -> tuple[float, ...]:
    """The ``norm_margin.bound`` of a design file (per mode; empty when absent or null)."""
    entry = data.get("norm_margin")
    bound = entry.get("bound") if isinstance(entry, dict) else None
    if bound is None:
        return ()
    if not isinstance(bound, list) or len(bound) != n_modes:
        raise ModelError(f"{source}: norm_margin.bound must be null or a list of {n_modes} numbers")
    return tuple(validation.real_number(v, name=f"{source}: norm_margin.bound", bounded=False) for v in bound)


def reverify(d: Design, *, source: str = "design") -> Design:
    """Recompute every check of ``d`` from its matrices (the file's ``checks`` are not trusted) and
    return it with the fresh checks and ``reverified=True``; raise DesignVerificationError naming
    the first check that fails. Checked: mu >= -1 (the theorems' range), Gd = I + mu G0 (eq:Gh_def), eq:homogeneous_eq0,
    K0 (G0 - I) = Y0 and A0 = A + B K0 (eq:A0_def), eq:homogeneous_identities and Lemma lem:Matrix,
    one P for a common Lyapunov function, the LMIs (:func:`paper_repro.verification.verify`), and
    the dwell-time requirements of a multiple-Lyapunov design (recomputed)."""
    if d.mu < MU_MIN:  # the LMIs may hold, but the theorems do not cover the law eq:u there
        raise DesignVerificationError(f"{source}: the design fails re-verification: mu = {d.mu:g} < {MU_MIN:g}, outside "
                                      "the theorems' range mu >= -1 (eq:u is unbounded near x = 0); give --no-verify "
                                      "(verify=False) to use it anyway as an unverified design")
    checks: dict[str, dict[str, Any]] = {}
    for i, md in enumerate(d.modes):
        checks.update(_relation_checks(md, d.mu, i))
        r = identity_residuals(A0=md.A0, B=md.B, Gd=md.Gd, mu=d.mu)
        checks.update(_residual_checks(r, i))
    if d.lyapunov == "common":
        spread = max(float(np.linalg.norm(md.P - d.modes[0].P)) for md in d.modes)
        checks["common_P"] = {"value": spread, "holds": spread == 0.0, "tolerance": 0.0,
                              "description": "max ||P_i - P_1||_F: one Lyapunov function for all modes (Theorem 1)"}
    rhos = np.broadcast_to(np.asarray(d.rho, dtype=float), (len(d.modes),))
    groups = [list(range(len(d.modes)))] if d.dilation == "common" else [[i] for i in range(len(d.modes))]
    for g in groups:
        lmi = _lmi_checks(d, g, rhos)
        checks.update({(f"mode{g[0] + 1}." if len(groups) > 1 else "") + k: _jsonable(v) for k, v in lmi.items()})
    if d.coordinates is not None:
        checks.update(d.coordinates.checks(Gd=d.modes[0].Gd, P=d.modes[0].P, A0=[md.A0 for md in d.modes],
                                           B=[md.B for md in d.modes], K=[md.K for md in d.modes]))
    _raise_failed(checks, f"{source}: the design fails re-verification",
                  "; give --no-verify (verify=False) to use it anyway as an unverified design")
    checks.update(_runtime(d))
    _raise_failed(checks, f"{source}: the design fails re-verification",
                  "; give --no-verify (verify=False) to use it anyway as an unverified design")
    dwell = d.dwell_time
    if d.lyapunov == "multiple" and d.dilation == "common":
        fresh = _dwell(d)
        differs = None if dwell is None else dwell_requirements.recomputed_differs(dwell, fresh)
        if differs:
            raise DesignVerificationError(f"{source}: the design fails re-verification: {differs}; give --no-verify "
                                          "(verify=False) to use it anyway as an unverified design")
        dwell = fresh
    return replace(d, checks=checks, dwell_time=dwell, reverified=True)


def _lmi_checks(d: Design, g: list[int], rhos: np.ndarray) -> dict:
    """The float LMI checks of the modes g: in the solver coordinates when the design has them (where
    float64 means something: paper_repro.coordinates), else in the user's."""
    c = d.coordinates
    if c is None:
        return verification.verify(A0=[d.modes[i].A0 for i in g], B=[d.modes[i].B for i in g], Gd=d.modes[g[0]].Gd,
                                   K=[d.modes[i].K for i in g], P=[d.modes[i].P for i in g], rho=[rhos[i] for i in g])
    return verification.verify(A0=[c.A0[i] for i in g], B=[c.B[i] for i in g], Gd=c.Gd, K=[c.K[i] for i in g],
                               P=[c.P] * len(g), rho=[rhos[i] for i in g])


def _runtime(d: Design) -> dict[str, dict[str, Any]]:
    """The checks of :mod:`paper_repro.runtime_checks` on ``d.controller()``, the object simulate runs."""
    checks = runtime_checks.runtime_checks(controller=d.controller(), modes=[md.plant for md in d.modes], rho=d.rho)
    return {k: _jsonable(v) for k, v in checks.items()}


def _raise_failed(checks: dict[str, dict[str, Any]], what: str, advice: str) -> None:
    """DesignVerificationError naming the first failing check, its value, tolerance and (runtime
    checks) the state where it is worst."""
    failed = next((k for k, c in checks.items() if not c["holds"]), None)
    if failed is None:
        return
    c = checks[failed]
    where = f" at x = [{', '.join(f'{v:.6g}' for v in c['worst_point'])}]" if c.get("worst_point") else ""
    raise DesignVerificationError(f"{what}: {failed} = {c['value']:.3g}{where} (tolerance {c['tolerance']:.3g}; "
                                  f"{c['description']}){advice}")


def _rel(residual: np.ndarray, scale: float) -> float:
    return float(np.linalg.norm(residual)) / max(scale, np.finfo(float).tiny)


def _relation_checks(md: ModeDesign, mu: float, i: int) -> dict[str, dict[str, Any]]:
    """The relations that tie a mode's matrices together (see :func:`reverify`)."""
    n = md.A.shape[0]
    I = np.eye(n)
    rows = [
        ("Gd_def", _rel(md.Gd - (I + mu * md.G0), 1 + np.linalg.norm(md.Gd)), "||Gd - (I + mu G0)||_F / (1 + ||Gd||_F) "
         "(eq:Gh_def)"),
        ("homogeneous_eq0", _rel(md.A @ md.G0 - md.G0 @ md.A + md.B @ md.Y0 - md.A, (1 + np.linalg.norm(md.A)) *
                                 (1 + np.linalg.norm(md.G0))), "||A G0 - G0 A + B Y0 - A||_F relative (eq:homogeneous_eq0)"),
        ("G0_B", _rel(md.G0 @ md.B, np.linalg.norm(md.G0) * np.linalg.norm(md.B)), "||G0 B||_F / (||G0|| ||B||) "
         "(eq:homogeneous_eq)"),
        ("K0_def", _rel(md.K0 @ (md.G0 - I) - md.Y0, (1 + np.linalg.norm(md.K0)) * (1 + np.linalg.norm(md.G0))),
         "||K0 (G0 - I) - Y0||_F relative (K0 = Y0 (G0 - I)^{-1}, eq:A0_def)"),
        ("A0_def", _rel(md.A0 - md.A - md.B @ md.K0, 1 + np.linalg.norm(md.A0)), "||A0 - (A + B K0)||_F relative "
         "(eq:A0_def)"),
    ]
    return {f"{name}_mode{i + 1}": {"value": v, "holds": v <= IDENTITY_RTOL, "tolerance": IDENTITY_RTOL, "description": d}
            for name, v, d in rows}


def _jsonable(check: Any) -> dict[str, Any]:
    """A check as JSON: dataclasses with value/holds (and optional tolerance/description) or dicts."""
    if isinstance(check, dict):
        return check
    out = {"value": float(check.value), "holds": bool(check.holds)}
    for key in ("tolerance", "description"):
        if hasattr(check, key):
            out[key] = getattr(check, key)
    if getattr(check, "worst_point", None) is not None:
        out["worst_point"] = list(check.worst_point)
    return out


#: Design-file check names of the fields of homogeneity.IdentityResiduals.
_RESIDUAL_CHECK_NAMES = {"commutator": "identity_commutator", "Gd_B": "identity_Gd_B", "nilpotency": "nilpotent_A0"}


def _residual_checks(r: IdentityResiduals, mode: int) -> dict[str, dict[str, Any]]:
    """The residuals ``r`` of eq:homogeneous_identities and Lemma lem:Matrix as design-file checks,
    labelled as ``mode``."""
    tol = IDENTITY_RTOL
    return {f"{_RESIDUAL_CHECK_NAMES[name]}_mode{mode + 1}": {"value": v, "holds": v <= tol, "tolerance": tol,
                                                             "description": d}
            for name, v, d in r.rows()}


def _dwell(d: Design) -> dwell_requirements.DwellRequirements:
    return dwell_requirements.for_design(Ps=[md.P for md in d.modes], Gd=d.modes[0].Gd, mu=d.mu,
                                       rho=np.atleast_1d(np.asarray(d.rho, dtype=float)))


def _checked_design_options(mu, rho, maximize_rho, lyapunov, dilation, cond_bound, gain_slack) -> tuple:
    validation.choice(dilation, name="dilation", choices=("common", "per-mode"))
    if lyapunov is None:
        lyapunov = "multiple" if dilation == "per-mode" else "common"
    validation.choice(lyapunov, name="lyapunov", choices=("common", "multiple"))
    if dilation == "per-mode" and lyapunov == "common":
        raise ModelError("dilation='per-mode' gives every mode its own Gd_i and P_i (mode-dependent Lyapunov "
                         "functions): lyapunov='common' is not possible with it; give lyapunov='multiple' or None")
    mu = validation.real_number(mu, name="mu")
    if mu < MU_MIN:
        raise MuNotAdmissibleError(f"mu = {mu:g} < {MU_MIN:g}: the theorems cover mu >= -1 only (for mu < -1 the law "
                                   "eq:u is unbounded near x = 0); admissible: mu >= -1 with Gd = I + mu G0 anti-Hurwitz")
    mu = validation.degree(mu, name="mu")
    if not isinstance(maximize_rho, (bool, np.bool_)):
        raise ModelError(f"maximize_rho must be True or False, got {maximize_rho!r}")
    if (rho is None) == (not maximize_rho):
        raise ModelError("give exactly one of rho and maximize_rho")
    if rho is not None:
        rho = validation.real_option(rho, name="rho", low=0.0, low_open=True)
    if cond_bound is not None:
        cond_bound = validation.real_option(cond_bound, name="cond_bound", low=1.0)
    if gain_slack is not None:
        gain_slack = validation.real_option(gain_slack, name="gain_slack", low=1.0)
    return mu, rho, lyapunov, cond_bound, gain_slack


def design(
    system: SwitchedLinearSystem,
    *,
    mu: float,
    rho: float | None = None,
    maximize_rho: bool = False,
    lyapunov: str | None = None,
    dilation: str = "common",
    cond_bound: float | None = None,
    certify: bool = True,
    gain_slack: float | None = GAIN_SLACK,
    coordinates: str = "auto",
) -> Design:
    """Design the homogeneous controller eq:u (``lyapunov="common"``, Theorem 1) or eq:u_M
    (``lyapunov="multiple"``, Theorem 3) for ``system`` at degree ``mu``.

    Numbers may be of any real number type (int, float, numpy scalars, Fraction, Decimal, exact
    strings such as ``"-1/10"``; :mod:`paper_repro.validation`). A multiple-Lyapunov design with a
    common dilation carries its dwell-time requirements (``dwell_time``,
    :mod:`paper_repro.dwell_requirements`). On a terminal, a progress bar on stderr names the stage
    (:mod:`paper_repro.progress`).

    Parameters
    ----------
    system : SwitchedLinearSystem
        The plant eq:switched_linear, every mode controllable.
    mu : real number
        The degree, ``mu >= -1`` (the theorems' range).
    rho : real number, optional
        The rate of eq:lyapunov_decay (1/s, > 0). Exactly one of ``rho`` and ``maximize_rho=True``.
    maximize_rho : bool
        Take the largest rho shown feasible.
    lyapunov : {"common", "multiple"} or None
        None (default): common, except for ``dilation="per-mode"``, which has one P_i per mode and so
        allows "multiple" only ("common" with it is a ModelError).
    dilation : {"common", "per-mode"}
        One G0 for every mode (the paper's), or one per mode (beyond the paper).
    cond_bound : real number, optional
        Bounds cond(X) in every solve (at a given rho, while maximizing rho, and in the gain stage;
        default tolerances.DEFAULT_COND_BOUND).
    certify : bool
        Certify the design exactly (:func:`paper_repro.certificate.certify`).
    gain_slack : real number or None
        The factor on cond(X) the gain stage may spend on smaller gains (None: best-conditioned X only;
        :mod:`paper_repro.synthesis`, "Gains").
    coordinates : {"auto", "user", "solver"}
        Where the LMIs are solved (:func:`paper_repro.coordinates.synthesize_common`; a common dilation
        only, per-mode dilations are solved in the user's).

    Returns
    -------
    Design
        G0, Gd and per mode Y0_i, K0_i, A0_i, K_i, P_i, with the checks; it has passed verification.

    Raises
    ------
    ModelError, UncontrollableModeError
        Bad input (naming the argument), an uncontrollable mode (exit 2).
    NoCommonDilationError, MuNotAdmissibleError, LMIInfeasibleError
        The theorems' hypotheses fail (also mu < -1; exit 3).
    SolverError
        No solver answer that verifies.
    """
    if not isinstance(system, SwitchedLinearSystem):
        raise ModelError(f"system must be a SwitchedLinearSystem, got {type(system).__name__}")
    mu, rho, lyapunov, cond_bound, gain_slack = _checked_design_options(mu, rho, maximize_rho, lyapunov, dilation,
                                                                        cond_bound, gain_slack)
    validation.choice(coordinates, name="coordinates", choices=_coordinates.CHOICES)
    require_controllable(system)
    kwargs = dict(rho=rho, maximize_rho=bool(maximize_rho), certify=certify, gain_slack=gain_slack)
    if cond_bound is not None:
        kwargs["cond_bound"] = cond_bound
    notes: list[str] = []
    with stages(total=3, desc="design") as stage:
        stage("homogenization (exact)")
        if dilation == "common":
            h = homogenize(system, mu=mu)
            homs = [h]
            if h.solution.rounding_consistent:
                notes.append(h.solution.rounding_note())
        else:
            homs = [homogenize(SwitchedLinearSystem(modes=(md,)), mu=mu) for md in system.modes]
        stage("LMIs" + (" (maximizing rho)" if maximize_rho else "") + (", exact certificate" if certify else ""))
        if dilation == "common":
            lmis = [_coordinates.synthesize_common(homs[0], B=system.B, lyapunov=lyapunov, choice=coordinates,
                                                    **kwargs)]
        else:
            lmis = [synthesize(A0=[h.A0[0]], B=[md.B], Gd=h.Gd, lyapunov="common", **kwargs)
                    for h, md in zip(homs, system.modes)]
            notes.append(
                "per-mode dilation (beyond the paper): each mode's closed loop is homogeneous for its own Gd_i, "
                "but Theorems 1 and 3 assume one dilation for all modes, so they do not cover switching between "
                "these modes; stability under switching is not guaranteed by the paper."
            )
        stage("checks, dwell times")
        return _assemble(system, homs, lmis, mu=mu, lyapunov=lyapunov, dilation=dilation, certify=certify, notes=notes)


def _exact_data_certificate(h: Homogenization, lmi, mu: float):
    """The exact certificate on the homogenization's exact A0_i, B_i, Gd and mu instead of their
    doubles: data with large denominators (e.g. a system from :func:`paper_repro.repair.repair`)
    are not recovered from doubles by the certificate's small-denominator rule."""
    obj = lambda M: np.array(M.tolist(), dtype=object)  # noqa: E731
    return certify(A0=[obj(M) for M in h.A0_exact], B=[obj(M) for M in h.solution.B_exact], Gd=obj(h.Gd_exact),
                   K=list(lmi.K), P=list(lmi.P), rho=lmi.rho, mu=exact_rational(mu))


def _assemble(system: SwitchedLinearSystem, homs: list[Homogenization], lmis: list, *, mu: float, lyapunov: str,
              dilation: str, certify: bool, notes: list[str]) -> Design:
    """The :class:`Design` from the homogenization(s) and LMI result(s): checks, certificate, dwell times."""
    # parts[i] = (homogenization, LMI result, index of mode i inside both)
    parts = [(homs[0], lmis[0], i) for i in range(system.N)] if dilation == "common" else \
        [(homs[i], lmis[i], 0) for i in range(system.N)]
    checks: dict[str, Any] = {}
    for i, (h, lmi, j) in enumerate(parts):
        checks.update(_residual_checks(h.residuals[j], i))
    for i, lmi in enumerate(lmis):
        tag = "" if len(lmis) == 1 else f"mode{i + 1}."
        checks.update({tag + k: _jsonable(v) for k, v in lmi.checks.items()})
    modes = tuple(ModeDesign(plant=md, G0=h.G0, Gd=h.Gd, Y0=h.Y0[j], K0=h.K0[j], A0=h.A0[j], K=lmi.K[j], P=lmi.P[j])
                  for md, (h, lmi, j) in zip(system.modes, parts))
    bounds = tuple(float(lmi.norm_margin_bound[j if lmi.lyapunov == "multiple" else 0])
                   for (_, lmi, j) in parts) if all(lmi.norm_margin_bound for lmi in lmis) else ()
    certs = [getattr(lmi, "certificate", None) for lmi in lmis]
    if dilation == "common" and certs[0] is not None and not certs[0].certified:
        certs = [_exact_data_certificate(homs[0], lmis[0], mu)]
    certified = None if not certify or any(c is None for c in certs) else all(bool(c.certified) for c in certs)
    cert_note = None if certified is not False else "; ".join(
        (f"mode {i + 1}: " if len(certs) > 1 else "") + certificate_reason(c) for i, c in enumerate(certs)
        if not c.certified)
    if len(lmis) == 1:
        rho_out = lmis[0].rho if np.isscalar(lmis[0].rho) else tuple(float(r) for r in lmis[0].rho)
    else:
        rho_out = tuple(float(np.atleast_1d(lmi.rho)[0]) for lmi in lmis)
    d = Design(
        name=system.name, mu=float(mu), lyapunov=lyapunov, dilation=dilation,
        modes=modes, rho=rho_out, checks=checks, scaling=lmis[0].scaling,
        rho_bracket=tuple(lmis[0].rho_bracket) if len(lmis) == 1 and lmis[0].rho_bracket else None,
        cond_bound=lmis[0].cond_bound, solver=", ".join(sorted({l.solver for l in lmis})), certified=certified,
        notes=tuple(notes), certificate_note=cert_note, norm_margin_bound=bounds,
        coordinates=lmis[0].coordinates if dilation == "common" else None,
    )
    if lyapunov == "multiple" and dilation == "common":
        d = replace(d, dwell_time=_dwell(d))
    d = replace(d, checks={**d.checks, **_runtime(d)})
    _raise_failed(d.checks, "design refused: the runtime law or norm fails its check", "")
    return d
