"""The nearest switched system that has a common G0 (eq:homogeneous_eq0-eq:homogeneous_eq).

Given a switched system (A_i, B_i, E_i), i = 1..N, whose A_i admit no common solution G0 of

    A_i G0 - G0 A_i + B_i Y0_i = A_i,   G0 B_i = 0                (eq:homogeneous_eq0, eq:homogeneous_eq)

find A_i' close to A_i (same B_i and E_i) for which one G0 serves every mode. The distance is the
Frobenius norm of the change of the stack (A_1, ..., A_N), absolute and relative to the norm of
the stack.

The problem. For a FIXED G0 the constraint, rewritten as A'(G0 - I) - G0 A' + B_i Y0_i = 0, is
linear in (A', Y0_i): with W_i a basis of the left null space of B_i (W_i B_i = 0) it reads
T_i(G0) vec A' = 0, T_i(G0) = W_i (x) (G0 - I)^T - (W_i G0) (x) I (row-major vec), so the nearest
A_i' is the orthogonal projection of A_i onto ker T_i(G0) and

    f(G0) = sum_i dist(A_i, ker T_i(G0))^2,   over {G0 : G0 B_i = 0 for every i}.

f is only lower semicontinuous: ker T_i(G0) is larger at special G0 (those of the chain structures
of the modes) and the minima sit there, so a plain descent on f from a generic point finds nothing.
The search (every step is reported in ``Repair.searched``):

1. **candidates**: each mode's own solution family (the exact solutions G0 of mode i alone, an
   affine set, cut down to G0 B_j = 0 for every j): on it mode i keeps A_i unchanged. Its exact
   minimum-norm member is evaluated, and the family parameters are optimized (step 2 restricted to
   the family);
2. **local optimization of the bilinear problem** from every candidate and from the least-squares
   G0 of the given (inconsistent) equations: the penalized problem
   min ||A' - A||^2 + lam ||T(G0) A'||^2 with A' eliminated for each G0 (variable projection:
   A' = (I + lam T^T T)^{-1} a, which is smooth in G0), solved by scipy's trust-region least squares
   with a continuation lam = 1, 1e2, ..., 1e8; the limit lam -> inf is the exact constraint;
3. **exact finish**: every G0 found is read as simple rationals (continued fractions, the simplest
   denominator that loses no more than :data:`paper_repro.nearest.SNAP_RTOL` of the floating-point
   distance) and the projection is computed exactly over the rationals (sympy ``DomainMatrix`` over QQ). Rational data
   and a rational G0 give a rational answer; the answer is the closest exact one whose modes are all
   controllable, so it is never farther than the best candidate.

Structure. Entries zero in every given A_i stay zero (``keep_zeros=True``): the projection is taken
within the matrices of that support. Without it the infimum need not be attained: G0 can diverge
while the distance tends to 0, by moving a mode to another controllability-index structure.

Check. The answer is verified exactly: :func:`paper_repro.homogeneity.solve_homogeneity` on the
repaired system finds a common G0 (rank M = rank [M | b] over QQ), every mode is controllable
(exact Kalman rank), and :func:`paper_repro.design.design` succeeds on it (``RepairCertificate``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import scipy.linalg
import scipy.optimize
import sympy

from .design import design
from .errors import HypothesisError, ModelError, SolverError
from .homogeneity import admissible_mu, solve_homogeneity
from .model import SwitchedLinearSystem, kalman_decompositions, require_controllable
from .progress import stages
from .nearest import (MAX_DIGITS, MAX_G0_DIGITS, Exact, Problem, exact_at, float_distance, operator_float, problem,
                      snap)

__all__ = ["SearchStep", "RepairCertificate", "Repair", "repair"]

#: Penalty weights of the continuation (step 2 of the module docstring).
PENALTY_WEIGHTS = tuple(10.0**k for k in range(10))
#: Stopping tolerances of each least-squares solve: 1e-12 keeps the distance to ~1e-12 relative,
#: far inside SNAP_RTOL.
LSQ_TOL = 1e-12
#: Weight of the pull ||p - p0||^2 towards the start of a local search (G0 entries are O(1)): it
#: fixes the directions the distance does not depend on, at a cost ~PULL in the objective; the
#: exact finish recomputes the distance without it.
PULL = 1e-8
#: A local search whose G0 grows beyond this factor times the larger of 1 and its start's norm is
#: abandoned (the infimum escaping to infinity, see "Structure").
G0_GROWTH_LIMIT = 100.0
#: rho of the design check (a feasible rho solves every smaller one, so a small value is tried first).
DESIGN_CHECK_RHO = 0.01
#: Rounding the answer's entries to simple fractions is kept when the rounded system passes the
#: exact check and is no farther than this fraction.
ROUND_RTOL = 1e-6


@dataclass(frozen=True)
class SearchStep:
    """One step of the search: ``kind`` ("candidate", "family", "local"), its ``start``, the exact
    distance of the system it leads to (``distance``; nan when it gave none), the rational G0 it
    ended at, the floating-point distance there, and a ``detail``."""

    kind: str
    start: str
    distance: float
    G0: sympy.Matrix | None
    float_distance: float
    detail: str


@dataclass(frozen=True)
class RepairCertificate:
    """The exact check of a repaired system.

    ``rank_coefficient`` = ``rank_augmented`` (exact ranks of eq:homogeneous_eq0-eq:homogeneous_eq
    for the repaired A_i') proves the common G0 exists; ``kalman_ranks`` the exact rank of each
    mode's controllability matrix (= n: controllable); ``design``: the ``paper-repro design`` run
    made on it (lyapunov, mu, rho, verified, certified) and ``design_error`` if none succeeded."""

    common_G0_exists: bool
    rank_coefficient: int
    rank_augmented: int
    kalman_ranks: tuple[int, ...]
    n: int
    design: dict | None
    design_error: str | None = None

    @property
    def holds(self) -> bool:
        """The common G0 exists, every mode is controllable, and the design run (when made) verified."""
        designed = self.design["verified"] if self.design is not None else self.design_error.startswith("not attempted")
        return self.common_G0_exists and all(r == self.n for r in self.kalman_ranks) and designed


@dataclass(frozen=True, eq=False)
class Repair:
    """The result of :func:`repair`.

    ``system``: the repaired system (the given one when it already has a common G0); ``distance``
    = ||(A_1' - A_1, ..., A_N' - A_N)||_F, ``relative_distance`` = distance / ||(A_1, ..., A_N)||_F,
    ``distance_squared`` exactly; ``G0``: the exact minimum-norm common solution for the repaired
    system (the one ``design`` uses), ``G0_search`` the rational G0 the search chose (the repaired
    A_i' are the projections for it); ``float_optimum``: the smallest distance met in floating point;
    ``searched``: every step; ``certificate``: the exact check; ``notes``."""

    system: SwitchedLinearSystem
    original: SwitchedLinearSystem
    changed: bool
    distance: float
    relative_distance: float
    distance_squared: sympy.Rational
    G0: sympy.Matrix
    G0_search: sympy.Matrix
    float_optimum: float
    keep_zeros: bool
    searched: tuple[SearchStep, ...]
    certificate: RepairCertificate
    seconds: float
    notes: tuple[str, ...] = ()

    @property
    def G0_float(self) -> np.ndarray:
        return np.array(self.G0.tolist(), dtype=float)

    def summary(self) -> str:
        """What was searched, one entry per kind of step.

        Returns
        -------
        str
            "K KIND step(s), best D" per kind of search step, joined by "; ".
        """
        kinds: dict[str, list[SearchStep]] = {}
        for s in self.searched:
            kinds.setdefault(s.kind, []).append(s)
        parts = []
        for kind, steps in kinds.items():
            d = [s.distance for s in steps if np.isfinite(s.distance)]
            parts.append(f"{len(steps)} {kind} step(s)" + (f", best {min(d):.6g}" if d else ""))
        return "; ".join(parts)


@dataclass(frozen=True, eq=False)
class _Affine:
    """G0(p) = G0c + sum_k p_k E_k and, per mode, T_i(G0(p)) = T0_i + sum_k p_k T_ik (T is affine
    in G0): what the penalized residual and its Jacobian need."""

    G0c: np.ndarray
    E: np.ndarray  # (P, n, n)
    T0: tuple[np.ndarray, ...]
    Tk: tuple[np.ndarray, ...]  # each (P, rows, |support|)
    a: tuple[np.ndarray, ...]

    @classmethod
    def of(cls, G0c: np.ndarray, E: np.ndarray, data: Problem) -> _Affine:
        n = data.n
        T0 = tuple(operator_float(G0c, W, data.support) for W in data.W)
        # T is affine in G0: T(G0c + E) - T(G0c) = kron(W, E^T) - kron(W E, I) on the support
        Tk = tuple(np.stack([np.kron(W, Ek.T)[:, data.support] - np.kron(W @ Ek, np.eye(n))[:, data.support]
                             for Ek in E]) if len(E) else np.zeros((0,) + T.shape) for W, T in zip(data.W, T0))
        return cls(G0c=G0c, E=E, T0=T0, Tk=Tk, a=tuple(A.ravel()[data.support] for A in data.A))

    def G0(self, p: np.ndarray) -> np.ndarray:
        return self.G0c + np.tensordot(p, self.E, 1)


def _penalized(p: np.ndarray, lam: float, aff: _Affine, p0: np.ndarray, jacobian: bool = False):
    """Residual of min ||A' - a||^2 + lam ||T A'||^2 with A' = (I + lam T^T T)^{-1} a eliminated
    (variable projection), stacked over modes, or its Jacobian in p; its squared norm tends to
    f(G0) as lam -> inf. dA' = -(I + lam T^T T)^{-1} lam (T_k^T T + T^T T_k) A'."""
    r, J = [], []
    for T0, Tk, a in zip(aff.T0, aff.Tk, aff.a):
        T = T0 + np.tensordot(p, Tk, 1)
        cho = scipy.linalg.cho_factor(np.eye(T.shape[1]) + lam * (T.T @ T))
        Ap = scipy.linalg.cho_solve(cho, a)
        if not jacobian:
            r += [Ap - a, np.sqrt(lam) * (T @ Ap)]
            continue
        TkA = Tk @ Ap  # (P, rows)
        rhs = lam * (np.tensordot(T @ Ap, Tk, axes=([0], [1])) + TkA @ T)  # (P, |support|)
        dA = -scipy.linalg.cho_solve(cho, rhs.T)  # (|support|, P)
        J += [dA, np.sqrt(lam) * (TkA.T + T @ dA)]
    # a small pull towards the start keeps directions the distance does not see from drifting
    if jacobian:
        return np.vstack(J + [np.sqrt(PULL) * np.eye(p.size)])
    return np.concatenate(r + [np.sqrt(PULL) * (p - p0)])


def _local_search(p0: np.ndarray, aff: _Affine) -> tuple[np.ndarray | None, str]:
    """The continuation of step 2 from parameters p0; (G0, detail), G0 None when it diverged."""
    if p0.size == 0:
        return aff.G0(p0), "no free parameters"
    p, bound = p0.copy(), G0_GROWTH_LIMIT * max(1.0, float(np.linalg.norm(aff.G0(p0))))
    nfev = 0
    for lam in PENALTY_WEIGHTS:
        res = scipy.optimize.least_squares(_penalized, p, jac=lambda q, *args: _penalized(q, *args, jacobian=True),
                                           args=(lam, aff, p0), method="trf", xtol=LSQ_TOL, ftol=LSQ_TOL, gtol=LSQ_TOL,
                                           max_nfev=1000)
        p, nfev = res.x, nfev + res.nfev
        if np.linalg.norm(aff.G0(p)) > bound:
            return None, f"abandoned: ||G0||_F grew beyond {bound:.3g} at lam = {lam:g} ({nfev} evaluations)"
    return aff.G0(p), f"penalty continuation lam = {PENALTY_WEIGHTS[0]:g}..{PENALTY_WEIGHTS[-1]:g}, {nfev} evaluations"


# --- the search ----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Family:
    """Mode i's exact solutions G0 = G0p + sum_k c_k F_k with G0 B_j = 0 for every j."""

    mode: int
    G0p: sympy.Matrix
    F: tuple[sympy.Matrix, ...]


def _family(system: SwitchedLinearSystem, i: int) -> _Family | None:
    """Mode i's solution family cut down to G0 B_j = 0 for every mode j (None when that is empty)."""
    sol = solve_homogeneity(system, modes=(i,)).exact
    n = system.n
    dirs = [G for G, _ in sol.free_directions if not G.is_zero_matrix]
    if dirs:
        basis = sympy.Matrix.hstack(*[G.reshape(n * n, 1) for G in dirs])
        dirs = [basis[:, j].reshape(n, n) for j in basis.rref()[1]]
    Bs = sympy.Matrix.hstack(*[md.B_exact for md in system.modes])
    c = sympy.symbols(f"c0:{len(dirs)}") if dirs else ()
    G = sol.G0 + sum((ck * F for ck, F in zip(c, dirs)), sympy.zeros(n, n))
    eqs = [e for e in (G * Bs) if e != 0]
    if not eqs:
        return _Family(mode=i, G0p=sol.G0, F=tuple(dirs))
    if not c:
        return None
    sols = sympy.linsolve(eqs, c)
    if not sols:
        return None
    (point,) = sols
    free = sorted(set().union(*[e.free_symbols for e in point]) & set(c), key=str)
    G0p = G.subs(dict(zip(c, point))).subs({s: 0 for s in free})
    F = [sympy.Matrix(G.subs(dict(zip(c, point)))).diff(s) for s in free]
    return _Family(mode=i, G0p=G0p, F=tuple(F))


class _Snapper:
    """Reads floating-point G0s exactly (:func:`_snap`), once per distinct G0: local searches from
    different starts often end at the same point."""

    def __init__(self, data: Problem):
        self.data, self.done, self.ceiling = data, [], np.inf
        self.scale = float(np.sqrt(sum(np.sum(A**2) for A in data.A)))

    def step(self, kind: str, start: str, G0: np.ndarray | None, detail: str) -> tuple[SearchStep, Exact | None]:
        if G0 is None:
            return SearchStep(kind=kind, start=start, distance=float("nan"), G0=None, float_distance=float("nan"),
                              detail=detail), None
        fd = float_distance(G0, self.data)
        for G, d, ex, how in self.done:
            if np.linalg.norm(G - G0) <= 1e-6 * max(1.0, np.linalg.norm(G)) and abs(d - fd) <= 1e-9 * max(1.0, d):
                break
        else:
            ex, how = snap(G0, self.data, target=fd, scale=self.scale, ceiling=self.ceiling)
            self.done.append((G0, fd, ex, how))
        if ex is not None:
            self.ceiling = min(self.ceiling, ex.distance)
        return SearchStep(kind=kind, start=start, distance=ex.distance if ex else float("nan"),
                          G0=ex.G0 if ex else None, float_distance=fd, detail=f"{detail}; G0 read exactly as: {how}"), ex


def _candidates(system: SwitchedLinearSystem, data: Problem, snapper: _Snapper):
    """Step 1 (with its family optimization): the steps, the exact answers and the best G0 per mode."""
    to_np = lambda M: np.array(M.tolist(), dtype=float)  # noqa: E731
    steps, answers, starts = [], [], []
    for i in range(system.N):
        where = f"mode {i + 1}'s solution family"
        fam = _family(system, i)
        if fam is None:
            steps.append(SearchStep(kind="candidate", start=where, distance=float("nan"), G0=None,
                                    float_distance=float("nan"),
                                    detail="empty: no solution of the mode alone has G0 B_j = 0 for every mode j"))
            continue
        ex = exact_at(fam.G0p, data)
        answers.append(ex)
        snapper.ceiling = min(snapper.ceiling, ex.distance)
        steps.append(SearchStep(kind="candidate", start=where, distance=ex.distance, G0=fam.G0p,
                                float_distance=ex.distance,
                                detail=f"its particular member (exact); the family has {len(fam.F)} free parameter(s)"))
        best = ex
        if fam.F:
            aff = _Affine.of(to_np(fam.G0p), np.stack([to_np(M) for M in fam.F]), data)
            G0, detail = _local_search(np.zeros(len(fam.F)), aff)
            step, fex = snapper.step("family", f"mode {i + 1}'s family parameters", G0,
                                     f"{len(fam.F)} parameter(s), {detail}")
            steps.append(step)
            if fex is not None:
                answers.append(fex)
                best = fex if fex.d2 < ex.d2 else ex
        starts.append((f"mode {i + 1}'s best candidate", to_np(best.G0), best.d2))
    return steps, answers, starts


def _search(system: SwitchedLinearSystem, data: Problem) -> tuple[list[SearchStep], list[Exact]]:
    """Steps 1-3 of the module docstring: every step and every exact answer met."""
    snapper = _Snapper(data)
    steps, answers, starts = _candidates(system, data, snapper)
    # from the best candidate (ties: the first) and from the least-squares G0 of the given equations
    starts = sorted(starts, key=lambda s: s[2])[:1]
    starts.append(("the least-squares G0 of the given equations", solve_homogeneity(system).numeric.G0, None))
    Wall, n = data.Wall, data.n
    basis = np.eye(n * Wall.shape[0]).reshape(-1, n, Wall.shape[0]) @ Wall  # G0 = C Wall, C free
    full = _Affine.of(np.zeros((n, n)), basis, data)
    for name, G0s, _ in starts:
        G0, detail = _local_search((G0s @ Wall.T).ravel(), full)
        step, ex = snapper.step("local", name, G0, f"over all G0 with G0 B_i = 0 ({n * Wall.shape[0]} "
                                                   f"parameters), {detail}")
        steps.append(step)
        if ex is not None:
            answers.append(ex)
    return steps, answers


# --- the answer ----------------------------------------------------------------------------------
def _rebuilt(system: SwitchedLinearSystem, A: Sequence[sympy.Matrix], name: str | None) -> SwitchedLinearSystem:
    """The system with A_i replaced, B_i and E_i kept (E = B stays the default when it was)."""
    modes = [{"A": Ai, "B": md.B_exact} | ({} if md.E_exact is md.B_exact else {"E": md.E_exact})
             for Ai, md in zip(A, system.modes)]
    return SwitchedLinearSystem.from_arrays(modes=modes, name=name)


def _controllable(system: SwitchedLinearSystem) -> bool:
    return all(dec.controllable for dec in kalman_decompositions(system))


def _rounded(answer: Exact, system: SwitchedLinearSystem, name: str) -> tuple[Exact, str | None]:
    """The answer with its entries read as simple fractions, kept only when the rounded system still
    has a common G0 exactly, is controllable and is no farther than ROUND_RTOL; else unchanged."""
    if all(v.q <= 1000 for A in answer.A for v in A):
        return answer, None
    for den in (10, 100, 1000):
        A = tuple(M.applyfunc(lambda v: sympy.Rational(Fraction(int(v.p), int(v.q)).limit_denominator(den)))
                  for M in answer.A)
        d2 = sum(sum((x - y) ** 2 for x, y in zip(Ai, md.A_exact)) for Ai, md in zip(A, system.modes))
        if float(d2) > float(answer.d2) * (1 + ROUND_RTOL) ** 2:
            continue
        candidate = _rebuilt(system, A, name)
        if solve_homogeneity(candidate).exists and _controllable(candidate):
            return Exact(G0=answer.G0, A=A, d2=sympy.Rational(d2)), f"entries rounded to denominators <= {den}"
    return answer, None


def _design_check(system: SwitchedLinearSystem, G0: sympy.Matrix) -> tuple[dict | None, str | None]:
    """Run ``design`` on the repaired system: mu = -1/10 (Example 1's) when admissible, else half the
    admissible lower end; mode-dependent Lyapunov functions (Theorem 3, always feasible for
    controllable modes) at rho = DESIGN_CHECK_RHO, else at the largest rho shown feasible.
    (A common Lyapunov function, Theorem 1, is a further condition on the system, not on G0.)"""
    interval = admissible_mu(G0)
    mu = -0.1 if interval.contains(-0.1) else float(interval.lower) / 2
    errors = []
    for rho in ({"rho": DESIGN_CHECK_RHO}, {"maximize_rho": True}):
        try:
            d = design(system, mu=mu, lyapunov="multiple", **rho)
        except (HypothesisError, SolverError) as exc:
            errors.append(f"{rho}: {type(exc).__name__}: {exc}")
            continue
        return {"lyapunov": "multiple", "mu": mu, "rho": d.rho, "verified": d.verified, "certified": d.certified}, \
            ("; ".join(errors) or None)
    return None, "; ".join(errors)


def _certificate(system: SwitchedLinearSystem, check_design: bool) -> tuple[RepairCertificate, sympy.Matrix | None]:
    sol = solve_homogeneity(system)
    kalman = tuple(dec.rank for dec in kalman_decompositions(system))
    design_run, error = (None, "no common G0") if not sol.exists else (
        _design_check(system, sol.exact.G0) if check_design else (None, "not attempted (check_design=False)"))
    cert = RepairCertificate(common_G0_exists=sol.exists, rank_coefficient=sol.exact.rank_coefficient,
                             rank_augmented=sol.exact.rank_augmented, kalman_ranks=kalman, n=system.n,
                             design=design_run, design_error=error)
    return cert, sol.exact.G0


def _stack_norm2(system: SwitchedLinearSystem) -> sympy.Rational:
    return sum((v**2 for md in system.modes for v in md.A_exact), sympy.Integer(0))


def repair(system: SwitchedLinearSystem, *, keep_zeros: bool = True, check_design: bool = True) -> Repair:
    """The nearest switched system (same B_i, E_i) whose A_i' admit a common G0.

    Parameters
    ----------
    system : SwitchedLinearSystem
        Every mode controllable (as :func:`paper_repro.design.design` requires).
    keep_zeros : bool
        Keep the entries that are zero in every A_i zero (module docstring, "Structure").
    check_design : bool
        Also run :func:`paper_repro.design.design` on the answer (``RepairCertificate.design``).

    Returns
    -------
    Repair
        The repaired system, the distance ||(A_i' - A_i)_i||_F (absolute and relative), the G0, what
        was searched and the exact check. A system that already has a common G0 is returned as it
        is (distance 0).

    Raises
    ------
    ModelError
        ``system`` is not a SwitchedLinearSystem; UncontrollableModeError (a ModelError) for an
        uncontrollable mode.
    SolverError
        No exactly verified answer with controllable modes was found.

    Examples
    --------
    >>> from paper_repro.model import SwitchedLinearSystem
    >>> s = SwitchedLinearSystem.from_arrays(modes=[([[0, 1], [0, 0]], [[0], [1]]), ([[0, 2], [1, 0]], [[0], [1]])])
    >>> r = repair(s, check_design=False)
    >>> r.changed, r.distance
    (False, 0.0)
    """
    start = time.perf_counter()
    if not isinstance(system, SwitchedLinearSystem):
        raise ModelError(f"repair takes a SwitchedLinearSystem, got {type(system).__name__}")
    require_controllable(system)
    total = _stack_norm2(system)
    if solve_homogeneity(system).exists:
        cert, G0 = _certificate(system, check_design)
        return Repair(system=system, original=system, changed=False, distance=0.0, relative_distance=0.0,
                      distance_squared=sympy.Integer(0), G0=G0, G0_search=G0, float_optimum=0.0,
                      keep_zeros=keep_zeros, searched=(), certificate=cert, seconds=time.perf_counter() - start,
                      notes=("the system already has a common G0: returned unchanged",))
    return _repair_inconsistent(system, keep_zeros=keep_zeros, check_design=check_design, total=total, start=start)


def _repair_inconsistent(system: SwitchedLinearSystem, *, keep_zeros: bool, check_design: bool, total,
                         start: float) -> Repair:
    notes: list[str] = []
    data = problem(system, keep_zeros)
    with stages(total=3, desc="repair") as stage:  # on a terminal's stderr only
        stage(f"search ({system.N} candidate families, local searches)")
        steps, answers = _search(system, data)
        stage("exact finish")
        name = f"{system.name or 'system'} (repaired: nearest with a common G0)"
        chosen = None
        for ans in sorted(answers, key=lambda a: a.d2):
            candidate = _rebuilt(system, ans.A, name)
            if _controllable(candidate):
                chosen = ans
                break
            notes.append(f"an answer at distance {ans.distance:.6g} was skipped: a mode lost controllability")
        if chosen is None:
            raise SolverError("repair found no system with a common G0 whose modes are all controllable "
                              f"(searched: {len(steps)} steps, {len(answers)} exact answers)")
        chosen, rounding = _rounded(chosen, system, name)
        if rounding:
            notes.append(rounding)
        repaired = _rebuilt(system, chosen.A, name)
        stage("exact check" + (" and design" if check_design else ""))
        cert, G0 = _certificate(repaired, check_design)
    if not cert.holds:
        raise SolverError(f"the repaired system failed its exact check: {cert}")
    finite = [s.float_distance for s in steps if np.isfinite(s.float_distance)]
    if min(finite) < chosen.distance * (1 - 1e-6):
        notes.append(f"the floating-point search reached distance {min(finite):.6g}, but no exact reading of its G0 "
                     f"within the digit bounds (MAX_G0_DIGITS = {MAX_G0_DIGITS}, MAX_DIGITS = {MAX_DIGITS}) was as "
                     f"close; the answer is the closest exact one found ({chosen.distance:.6g})")
    return Repair(system=repaired, original=system, changed=True, distance=chosen.distance,
                  relative_distance=chosen.distance / float(sympy.sqrt(total)), distance_squared=chosen.d2,
                  G0=G0, G0_search=chosen.G0, float_optimum=min(finite), keep_zeros=keep_zeros,
                  searched=tuple(steps), certificate=cert, seconds=time.perf_counter() - start,
                  notes=tuple(notes))
