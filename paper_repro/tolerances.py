"""The package's named tolerances, each with the reason for its value (docs/contracts.md, "Conventions").

Every module that compares a computed number with a threshold imports it from here; a test or a
function that needs another value says why where it uses it.

>>> from paper_repro import tolerances
>>> tolerances.IDENTITY_RTOL, tolerances.HNORM_RTOL
(1e-09, 1e-12)
"""

__all__ = ["CERTIFICATE_DATA_RTOL", "DECAY_ATOL", "DECAY_RTOL", "DEFAULT_COND_BOUND", "EIGENVALUE_ZERO_RTOL",
           "GAIN_SLACK", "HNORM_RTOL", "IDENTITY_RTOL", "ROUNDOFF_DISPLAY", "SETTLE_RTOL", "SIMULATE_RTOL"]

#: Relative residual at which an equation or identity counts as satisfied: eq:homogeneous_eq0,
#: eq:homogeneous_eq, eq:homogeneous_identities (||A0 Gd - (Gd + mu I) A0|| / (||A0|| ||Gd||),
#: ||Gd B - B|| / ||B||), the symmetry of P (which is then replaced by (P + P^T)/2), G_d E = lambda E
#: (the exact scaling of eq:dis_con), and the relations between a design file's matrices (Gd = I + mu G0,
#: K0 (G0 - I) = Y0, A0 = A + B K0, eq:homogeneous_eq0, re-checked on load). One name for all of them:
#: a module that needs this value imports it, never an alias.
#: The equations have O(1) integer-like coefficients for the systems at hand, so float64 residuals
#: are ~1e-15; 1e-9 leaves six digits of room above rounding and is far below any real violation
#: (the paper's printed data violate them at 1e-2 and above).
IDENTITY_RTOL = 1e-9

#: Relative tolerance of the canonical homogeneous norm ||x||_d, i.e. absolute tolerance on
#: s = ln ||x||_d: three orders above the ~1e-15 rounding of evaluating ||d(-s) x||_P, and below
#: the 1e-9 of the identities, so that a norm error never decides an identity or decay check.
HNORM_RTOL = 1e-12

#: Real parts of eigenvalues below this times max(1, |lambda|_max) are rounding of exact zeros
#: (nilpotent or zero eigenvalues of G0 computed in float64 land at ~1e-16 |G0|): they bound no mu.
EIGENVALUE_ZERO_RTOL = 1e-12

#: eq:lyapunov_decay on samples of a simulated V(t): V <= envelope (1 + DECAY_RTOL) + DECAY_ATOL.
#: A closed loop integrated at rtol 1e-8 to 1e-9 accumulates a relative error below 1e-7 over the
#: horizons used, and the designs' LMI slack is ~1e-4 relative, so 1e-6 separates the two.
DECAY_RTOL = 1e-6

#: Absolute slack of the same check: V near a settled state, where the envelope is 0 for mu < 0.
DECAY_ATOL = 1e-9

#: Default settle threshold relative to V_{sigma(0)}(x0): the loop counts as settled once
#: ||x||_{d,sigma} <= SETTLE_RTOL ||x0||_{d,sigma(0)} (a millionth of the initial size), well above
#: the HNORM_RTOL accuracy of the norm and the integrator's atol.
SETTLE_RTOL = 1e-6

#: Relative residuals below this are printed as round-off in the tables: their digits vary with the
#: BLAS, so printing them would make the tables machine-dependent.
ROUNDOFF_DISPLAY = 1e-12

#: Relative rounding of float data before the exact certificate rationalizes it: a few hundred ulps of
#: the matrix scale, the round-off of forming T A0 T^{-1} etc. in float64.
CERTIFICATE_DATA_RTOL = 1e-13

#: The default relative tolerance of the adaptive integrator (paper_repro.simulate's, the
#: CLI's default too): its global error, a modest multiple of it, stays below DECAY_RTOL over the
#: horizons used, so the decay check sees the dynamics and not the integration.
SIMULATE_RTOL = 1e-9

#: The default bound on cond(X) (I <= X <= t I, t <= DEFAULT_COND_BOUND) in every LMI solve of
#: paper_repro.synthesis: the float64 error of the returned blocks, ~cond(X) eps |data|, then stays
#: far below the 1e-3 margin the LMIs are imposed with (synthesis docstring, "Margins").
DEFAULT_COND_BOUND = 1e4

#: The conditioning the gain stage of paper_repro.synthesis may give up for smaller gains
#: (t <= GAIN_SLACK t*; synthesis docstring, "Gains"): 10 % of conditioning for gains about three times smaller.
GAIN_SLACK = 1.1
