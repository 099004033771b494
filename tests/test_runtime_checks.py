"""A design is verified through the code that will run it (issue 17): the reproducer that the
package once certified and that diverged, planted wrong kernels and laws that must be refused, the
norm's margin, and the boundaries of mu."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from paper_repro.controller import HomogeneousController
from paper_repro.decay import check_decay
from paper_repro.design import MU_MIN, Design, design
from paper_repro.errors import DesignVerificationError, MuNotAdmissibleError
from paper_repro.homogeneity import homogenize
from paper_repro.model import SwitchedLinearSystem
from paper_repro.simulate import simulate

hnorm_module = importlib.import_module("paper_repro.hnorm")  # the module (the package binds the function)

#: Issue 17's reproducer: Gd = I + mu G0 has the double eigenvalues 1 and 1 - mu.
MIMO4 = SwitchedLinearSystem.from_arrays(modes=[(
    [[1, 2, 0, -1], [0, -1, 1, 0], [2, 0, 0, 1], [-1, 1, 0, 3]],
    [[1, 0], [0, 0], [0, 1], [1, 1]],
)], name="mimo4")
X0 = np.array([1.0, -1.0, 0.5, 0.0])
#: The done-when of issue 17: lambda_min(P Gd + Gd^T P, P) above 0.1 (HCS's designs: above 0.3).
MARGIN_WANTED = 0.1


@pytest.fixture(scope="module", params=[-0.5, -0.25])
def mimo4_design(request):
    return design(MIMO4, mu=request.param, rho=1.0)


def test_reproducer_settles_within_its_bound(mimo4_design):
    """The design the package used to certify while |x| grew to ~18: it now settles within
    eq:finite_time_stability's bound, meets eq:lyapunov_decay on the run, and its norm's margin
    is above 0.1."""
    d = mimo4_design
    assert all(d.norm_margin[i] > MARGIN_WANTED for i in range(len(d.modes))), d.norm_margin
    assert d.norm_margin_bound and d.norm_margin[0] >= d.norm_margin_bound[0] * (1 - 1e-6)
    runtime = {k: c for k, c in d.checks.items() if ".runtime_" in k}
    assert len(runtime) == 3 and all(c["holds"] for c in runtime.values()), runtime
    ctrl = d.controller()
    res = simulate(d.system(), ctrl, x0=X0, t_final=5.0)
    V0 = ctrl.lyapunov(X0, 0)
    bound = V0 ** (-d.mu) / (-d.mu * d.rho)  # eq:finite_time_stability
    assert res.settled_at is not None and res.settled_at <= bound, (res.settled_at, bound)
    assert np.all(np.diff(res.V) <= 1e-9 * V0)  # V decreases along the run (|x| may grow transiently)
    assert check_decay(res.t, res.V, mu=d.mu, rho=d.rho).holds


def _wrong_basis_modal_data(norm):
    """The kernel data of issue 17's bug: the real parts of a complex basis of the repeated
    eigenspace (V and V^{-1} no longer inverse to each other)."""
    data = _REAL_MODAL_DATA(norm)
    rng = np.random.default_rng(1)
    V = data.V.astype(complex)
    mix = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
    V[:, :2] = V[:, :2] @ mix
    Vinv = np.linalg.inv(V)
    return hnorm_module._finish_modal(norm, V.real, Vinv.real, norm.dilation.modal_form.L, np.array(
        [norm.dilation.modal_form.rates, norm.dilation.modal_form.frequencies, norm.dilation.modal_form.kinds,
         np.zeros(norm.n)]))


_REAL_MODAL_DATA = hnorm_module._modal_data


def test_planted_wrong_kernel_basis_is_refused(monkeypatch):
    """The LMIs and the exact certificate cannot see a wrong d(s); the runtime checks do: the
    design is refused (exit 3), naming the norm check and the state where it is worst."""
    monkeypatch.setattr(hnorm_module, "_modal_data", _wrong_basis_modal_data)
    with pytest.raises(DesignVerificationError, match=r"mode1\.runtime_norm_\w+ = .* at x = \[") as err:
        design(MIMO4, mu=-0.5, rho=1.0)
    assert err.value.exit_code == 3


def test_planted_wrong_law_is_refused(monkeypatch):
    """A law that is 10% too weak in its homogeneous part: the decay check through the runtime law
    fails (the norm checks hold)."""
    original = HomogeneousController.__call__

    def weak(self, x, sigma):
        return original(self, x, sigma) - 0.1 * self.homogeneous_part(x, sigma)

    monkeypatch.setattr(HomogeneousController, "__call__", weak)
    with pytest.raises(DesignVerificationError, match=r"mode1\.runtime_decay = .* at x = \["):
        design(MIMO4, mu=-0.5, rho=1.0)


def test_single_point_path_is_checked_off_the_sphere_when_uncompiled(monkeypatch):
    """Without a compiled law (a defective Gd, the literal reading) the single-point path is checked
    at a few points only; they include images d(s)x, so a single-point norm wrong only away from the
    sphere (1% high where V > 10) is refused."""
    original = HomogeneousController.lyapunov

    def wrong_off_sphere(self, x, sigma):
        v = original(self, x, sigma)
        return v * 1.01 if np.ndim(x) == 1 and v > 10 else v

    monkeypatch.setattr(HomogeneousController, "stacked_law", property(lambda self: None))
    monkeypatch.setattr(HomogeneousController, "lyapunov", wrong_off_sphere)
    with pytest.raises(DesignVerificationError, match=r"mode1\.runtime_norm_homogeneity = .* at x = \["):
        design(MIMO4, mu=-0.5, rho=1.0)


def test_design_file_with_wrong_kernel_is_refused_on_load(tmp_path, monkeypatch):
    """Loading re-verifies through the runtime objects too."""
    path = tmp_path / "d.json"
    design(MIMO4, mu=-0.5, rho=1.0).save(path)
    assert Design.load(path).verified
    monkeypatch.setattr(hnorm_module, "_modal_data", _wrong_basis_modal_data)
    with pytest.raises(DesignVerificationError, match="runtime_norm"):
        Design.load(path)


def test_design_file_records_runtime_checks_and_margin(tmp_path):
    path = tmp_path / "d.json"
    design(MIMO4, mu=-0.5, rho=1.0).save(path)
    data = json.loads(path.read_text())
    names = {k for k in data["checks"] if ".runtime_" in k}
    assert names == {"mode1.runtime_norm_sphere", "mode1.runtime_norm_homogeneity", "mode1.runtime_decay"}
    for k in names:
        assert len(data["checks"][k]["worst_point"]) == 4 and data["checks"][k]["holds"]
    assert data["norm_margin"]["lambda_min"][0] > MARGIN_WANTED and data["norm_margin"]["bound"][0] > 0


@pytest.mark.parametrize("mu", [MU_MIN - 1e-12, MU_MIN - 0.2])
def test_mu_below_minus_one_is_refused(mu, tmp_path):
    """mu < -1 is outside the theorems' range: refused by design (exit 3) and on load, even when a
    design file's LMIs hold (the file is a valid mu = -1 design with its mu edited)."""
    with pytest.raises(MuNotAdmissibleError):
        design(MIMO4, mu=mu, rho=1.0)
    path = tmp_path / "d.json"
    design(MIMO4, mu=MU_MIN, rho=1.0).save(path)
    data = json.loads(path.read_text())
    data["mu"] = mu
    path.write_text(json.dumps(data))
    with pytest.raises(DesignVerificationError, match="mu = "):
        Design.load(path)


def test_mu_interval_edge_is_open():
    """Gd = I + mu G0 is anti-Hurwitz on an open interval: at its edge an eigenvalue of Gd is 0
    (refused), just inside it is accepted. A 3-chain: G0 eigenvalues 0, -1, -2, edge mu = 1/2."""
    chain = SwitchedLinearSystem.from_arrays(modes=[([[0, 1, 0], [0, 0, 1], [0, 0, 0]], [[0], [0], [1]])])
    interval = homogenize(chain, mu=0.25).mu_interval
    assert interval.upper == 0.5 and not interval.contains(0.5) and interval.contains(0.5 - 1e-6)
    with pytest.raises(MuNotAdmissibleError):
        homogenize(chain, mu=0.5)
    inside = homogenize(chain, mu=0.5 - 1e-6)
    assert np.min(np.linalg.eigvals(inside.Gd).real) > 0
