"""Generated switched systems for the property tests of the theorems (tests/test_theorems.py).

Every generator is a plain seeded function (``numpy.random.default_rng(seed)``) returning a
:class:`Generated`; the hypothesis strategies below only draw the seed and the sizes and call them,
so a failing example is reproduced by calling the function with the printed arguments.

Systems meeting the hypotheses of Theorems 1 and 3 (label theorem:free_disturbances and
theorem:free_disturbances_MLF). Each mode is in block-chain (Brunovsky-like) form for one common
partition of n into m chains of lengths k_1, ..., k_m (k_j >= 1, sum n):

- inside chain j, the non-actuated rows are x_{j,l}' = c_{j,l} x_{j,l+1} with non-zero
  coefficients c (each mode is controllable), shared by the modes or not (``coefficients``);
- the last row of each chain (the actuated row) is an arbitrary integer row a_j^T x + b_j^T u, and
  the m x m block of B on the actuated rows is invertible (different per mode).

For every such mode G0 = blockdiag(diag(-(k_j - 1), ..., -1, 0)) solves eq:homogeneous_eq0-eq:homogeneous_eq
(A G0 - G0 A has c_{j,l} (g_{l+1} - g_l) = c_{j,l} on the chain entries, the actuated rows are
absorbed by B Y0, and G0 B = 0 because B lives on the rows where G0 is 0): the chain partition,
not the coefficients, fixes G0, so all modes share it. A common change of coordinates
x -> T x (T unimodular: integer with integer inverse, so the data stay exact rationals; cond(T)
bounded) makes G0 = T G0_canonical T^{-1} full and non-diagonal.

Violators:

- :func:`different_structure_system`: two modes with different chain structure (mode 2 is mode 1
  with its non-actuated coordinates permuted), so no common G0 exists although each mode alone
  is homogeneous;
- :func:`uncontrollable_system`: one chain coefficient of one mode set to 0;
- :func:`inadmissible_mu`: a degree mu beyond the admissible interval of Gd = I + mu G0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy
from hypothesis import strategies as st

from paper_repro.model import SwitchedLinearSystem

__all__ = [
    "Generated",
    "chain_lengths",
    "unimodular",
    "homogeneous_system",
    "different_structure_system",
    "uncontrollable_system",
    "inadmissible_mu",
    "nilpotent_matrix",
    "systems",
    "sizes",
]

#: Chain coefficients (the non-actuated rows x_{j,l}' = c x_{j,l+1}), ``coefficients=``:
#: "common": drawn once from POSITIVE_COEFFICIENTS and shared by all modes (the modes then differ
#: in their actuated rows and B blocks only; a common Lyapunov function exists, Theorem 1);
#: "perturbed": the shared ones times a per-mode factor in PERTURBATION_FACTORS;
#: "any": drawn per mode from ANY_COEFFICIENTS, signs included (modes differ enough that a common
#: Lyapunov function often does not exist: the setting of Theorem 3).
POSITIVE_COEFFICIENTS = (sympy.Rational(1), sympy.Rational(2), sympy.Rational(1, 2), sympy.Rational(3, 2))
ANY_COEFFICIENTS = POSITIVE_COEFFICIENTS + (sympy.Rational(-1), sympy.Rational(-2))
#: Per-mode factors on shared chain coefficients for ``coefficients="perturbed"``.
PERTURBATION_FACTORS = (sympy.Rational(1), sympy.Rational(5, 4), sympy.Rational(4, 5))
COEFFICIENT_KINDS = ("common", "perturbed", "any")
#: Bound on cond_2(T): keeps the transformed data O(1)-conditioned so the 1e-9 tolerances of
#: docs/contracts.md stay meaningful (rounding of T A T^{-1} is ~cond(T) eps).
MAX_COND_T = 15.0


@dataclass(frozen=True, eq=False)
class Generated:
    """A generated system and how it was built.

    ``system``: the switched plant (exact rational data). ``chains``: the chain lengths
    (k_1, ..., k_m). ``T`` (n, n): the common change of coordinates (sympy, unimodular).
    ``G0_canonical`` (n, n) float: T blockdiag(diag(-(k_j - 1), ..., 0)) T^{-1}, one solution of
    eq:homogeneous_eq0-eq:homogeneous_eq (None for violators without a common one). ``args``: the
    generator call that reproduces it.
    """

    system: SwitchedLinearSystem
    chains: tuple[int, ...]
    T: sympy.Matrix
    G0_canonical: np.ndarray | None
    args: dict

    @property
    def mu_upper(self) -> float:
        """sup of the admissible mu for G0_canonical: Gd = I + mu G0 has eigenvalues 1 - mu (k - 1),
        anti-Hurwitz iff mu < 1 / (k_max - 1) (inf when every chain has length 1)."""
        k = max(self.chains)
        return np.inf if k == 1 else 1.0 / (k - 1)

    def __repr__(self) -> str:
        return f"Generated({self.args}, chains={self.chains})"


def chain_lengths(n: int, m: int, rng: np.random.Generator) -> tuple[int, ...]:
    """A random composition of n into m positive parts (needs 1 <= m <= n)."""
    if not 1 <= m <= n:
        raise ValueError(f"need 1 <= m <= n, got n = {n}, m = {m}")
    cuts = np.sort(rng.choice(np.arange(1, n), size=m - 1, replace=False)) if m > 1 else np.array([], dtype=int)
    edges = np.concatenate(([0], cuts, [n]))
    return tuple(int(k) for k in np.diff(edges))


def unimodular(n: int, rng: np.random.Generator, *, max_cond: float = MAX_COND_T) -> sympy.Matrix:
    """T = L U with L unit lower and U unit upper triangular, entries in {-1, 0, 1}: det T = 1 and
    T^{-1} is an integer matrix. Redrawn until cond_2(T) <= max_cond and T is not diagonal."""
    while True:
        L = np.tril(rng.integers(-1, 2, size=(n, n)), -1) + np.eye(n, dtype=int)
        U = np.triu(rng.integers(-1, 2, size=(n, n)), 1) + np.eye(n, dtype=int)
        T = L @ U
        if np.linalg.cond(T) <= max_cond and np.count_nonzero(T - np.diag(np.diag(T))) >= n - 1:
            return sympy.Matrix(T.tolist())


def _canonical_G0(chains: tuple[int, ...]) -> sympy.Matrix:
    return sympy.diag(*[g for k in chains for g in range(-(k - 1), 1)])


def _actuated_rows(chains: tuple[int, ...]) -> list[int]:
    return list(np.cumsum(chains) - 1)


def _chain_mode(chains: tuple[int, ...], rng: np.random.Generator, coefficients) -> tuple[sympy.Matrix, sympy.Matrix]:
    """One mode (A, B) in block-chain form for the partition ``chains`` (see the module docstring).
    ``coefficients``: a tuple to draw each chain coefficient from, or a list of n - m fixed ones."""
    n, m = sum(chains), len(chains)
    A, B = sympy.zeros(n, n), sympy.zeros(n, m)
    start = 0
    act = _actuated_rows(chains)
    fixed = iter(coefficients) if isinstance(coefficients, list) else None
    for k in chains:
        for l in range(k - 1):
            c = next(fixed) if fixed is not None else coefficients[int(rng.integers(len(coefficients)))]
            A[start + l, start + l + 1] = c
        start += k
    for r in act:
        for c in range(n):
            A[r, c] = int(rng.integers(-2, 3))
    # invertible actuated block: unimodular times a diagonal of nonzero integers
    Ub = unimodular(m, rng, max_cond=20.0) if m > 1 else sympy.eye(1)
    Db = sympy.diag(*[int(rng.choice([-2, -1, 1, 2])) for _ in range(m)])
    Bact = Ub * Db
    for i, r in enumerate(act):
        for j in range(m):
            B[r, j] = Bact[i, j]
    return A, B


def _transform(modes, T: sympy.Matrix, E: str):
    Ti = T.inv()
    out = []
    for A, B in modes:
        At, Bt = T * A * Ti, T * B
        out.append((At, Bt, sympy.eye(A.rows) if E == "identity" else Bt))
    return out


def homogeneous_system(seed: int, *, n: int = 4, m: int = 1, N: int = 2, coefficients: str = "common",
                       E: str = "matched", chains: tuple[int, ...] | None = None) -> Generated:
    """N modes of one block-chain structure (n states, m inputs) under a common unimodular T.

    ``coefficients``: "common", "perturbed" or "any" (see COEFFICIENT_KINDS above).
    ``E``: "matched" (E_i = B_i) or "identity" (E_i = I_n: a disturbance entering every state,
    the unmatched case of Theorem thm:disturbances).
    ``chains``: the chain lengths (m of them, summing to n); default a random composition. Equal
    lengths give Gd = I + mu G0 repeated eigenvalues (the normal MIMO case).
    """
    if coefficients not in COEFFICIENT_KINDS:
        raise ValueError(f"coefficients must be one of {COEFFICIENT_KINDS}, got {coefficients!r}")
    rng = np.random.default_rng(seed)
    if chains is None:
        chains = chain_lengths(n, m, rng)
    elif len(chains) != m or sum(chains) != n or min(chains) < 1:
        raise ValueError(f"chains {chains} is not a composition of n = {n} into m = {m} parts")
    T = unimodular(n, rng)
    shared = [POSITIVE_COEFFICIENTS[int(rng.integers(len(POSITIVE_COEFFICIENTS)))] for _ in range(n - m)]
    if coefficients == "common":
        per_mode = [list(shared) for _ in range(N)]
    elif coefficients == "perturbed":
        per_mode = [[c * PERTURBATION_FACTORS[int(rng.integers(len(PERTURBATION_FACTORS)))] for c in shared]
                    for _ in range(N)]
    else:
        per_mode = [ANY_COEFFICIENTS] * N
    modes = [_chain_mode(chains, rng, coeffs) for coeffs in per_mode]
    system = SwitchedLinearSystem.from_arrays(modes=_transform(modes, T, E), name=f"generated seed {seed}")
    G0 = np.array((T * _canonical_G0(chains) * T.inv()).tolist(), dtype=float)
    return Generated(system=system, chains=chains, T=T, G0_canonical=G0,
                     args=dict(seed=seed, n=n, m=m, N=N, coefficients=coefficients, E=E, chains=chains))


def different_structure_system(seed: int, *, n: int = 4) -> Generated:
    """Two single-input modes, each a chain (hence each alone homogeneous), of different structure.

    Mode 1 is the chain x_1 -> x_2 -> ... -> x_n (x_n actuated). Mode 2 is the chain with the
    non-actuated coordinates 1..n-1 in reverse order: x_{n-1} -> ... -> x_1 -> x_n. A common G0
    would need G0 e_n = 0 and the eigenvector structure of both chains at once; the exact rank
    test of eq:homogeneous_eq0-eq:homogeneous_eq shows none exists (n >= 3).
    """
    if n < 3:
        raise ValueError("two chains of different structure need n >= 3")
    rng = np.random.default_rng(seed)
    chains = (n,)
    A1, B1 = _chain_mode(chains, rng, POSITIVE_COEFFICIENTS)
    A2, B2 = _chain_mode(chains, rng, POSITIVE_COEFFICIENTS)
    perm = list(range(n - 2, -1, -1)) + [n - 1]  # reverse the non-actuated coordinates
    Pm = sympy.zeros(n, n)
    for i, j in enumerate(perm):
        Pm[i, j] = 1
    A2, B2 = Pm * A2 * Pm.T, Pm * B2
    T = unimodular(n, rng)
    system = SwitchedLinearSystem.from_arrays(modes=_transform([(A1, B1), (A2, B2)], T, "matched"),
                                              name=f"different structure seed {seed}")
    return Generated(system=system, chains=chains, T=T, G0_canonical=None, args=dict(seed=seed, n=n))


def uncontrollable_system(seed: int, *, n: int = 4, m: int = 1, N: int = 2) -> Generated:
    """:func:`homogeneous_system` with one chain coefficient of the last mode set to 0 (needs a chain
    of length >= 2): that mode's pair (A, B) is not controllable (the states above the cut are not
    reached by u), while a common G0 still solves eq:homogeneous_eq0-eq:homogeneous_eq."""
    g = homogeneous_system(seed, n=n, m=m, N=N)
    j = next((i for i, k in enumerate(g.chains) if k >= 2), None)
    if j is None:
        raise ValueError(f"chains {g.chains} have no link to cut (every chain has length 1)")
    Ti = g.T.inv()
    modes = []
    for i, md in enumerate(g.system.modes):
        A, B = Ti * md.A_exact * g.T, Ti * md.B_exact  # back in block-chain coordinates
        if i == g.system.N - 1:
            row = sum(g.chains[:j])  # first row of chain j: x_{j,1}' = c x_{j,2} -> 0
            A[row, row + 1] = 0
        modes.append((A, B))
    system = SwitchedLinearSystem.from_arrays(modes=_transform(modes, g.T, "matched"), name=f"uncontrollable seed {seed}")
    return Generated(system=system, chains=g.chains, T=g.T, G0_canonical=g.G0_canonical,
                     args=dict(g.args, uncontrollable_mode=g.system.N))


def inadmissible_mu(g: Generated, factor: float = 1.5) -> float:
    """A degree at which Gd = I + mu G0_canonical is not anti-Hurwitz: factor * 1 / (k_max - 1)
    (factor >= 1: at least the boundary, where an eigenvalue of Gd is <= 0)."""
    if not np.isfinite(g.mu_upper):
        raise ValueError("every chain has length 1: G0 = 0 and every mu is admissible")
    return factor * g.mu_upper


def nilpotent_matrix(seed: int, n: int) -> np.ndarray:
    """X = S J S^{-1} with J a nilpotent Jordan matrix (random block sizes, random non-zero
    superdiagonal scale) and S a random well-conditioned matrix (cond <= 50)."""
    rng = np.random.default_rng(seed)
    blocks = chain_lengths(n, int(rng.integers(1, n + 1)), rng)
    J = np.zeros((n, n))
    start = 0
    for k in blocks:
        for l in range(k - 1):
            J[start + l, start + l + 1] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
        start += k
    while True:
        S = rng.normal(size=(n, n))
        if np.linalg.cond(S) <= 50.0:
            return S @ J @ np.linalg.inv(S)


# --- hypothesis strategies --------------------------------------------------------------------------
@st.composite
def sizes(draw, *, n=(2, 6), m=(1, 3), N=(1, 4)):
    """(n, m, N) with m <= n."""
    nn = draw(st.integers(*n))
    mm = draw(st.integers(m[0], min(m[1], nn)))
    return nn, mm, draw(st.integers(*N))


@st.composite
def systems(draw, *, n=(2, 6), m=(1, 3), N=(1, 4), coefficients: str = "common", E: str = "matched"):
    """A :func:`homogeneous_system` with drawn sizes and seed."""
    nn, mm, NN = draw(sizes(n=n, m=m, N=N))
    seed = draw(st.integers(0, 2**31 - 1))
    return homogeneous_system(seed, n=nn, m=mm, N=NN, coefficients=coefficients, E=E)
