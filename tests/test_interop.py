"""python-control interop (issue 19, item 8), following its conventions: a design's controller and
closed loop as ``NonlinearIOSystem``s whose responses match :func:`paper_repro.simulate.simulate`, a
run as ``TimeResponseData``, ``from_statespace`` of one system, and ``t_eval`` checked as scipy does;
plus Ctrl-C in the library (:class:`paper_repro.errors.RunInterrupted`)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from paper_repro.closed_loop import ModeClock
from paper_repro.design import design
from paper_repro.errors import ModelError, RunInterrupted
from paper_repro.model import SwitchedLinearSystem
from paper_repro.signals import PeriodicSwitching, RandomDwellSwitching
from paper_repro.simulate import simulate

#: Both integrators at rtol 1e-11 over 1.5 s, solve_ivp stepping across the switches without knowing
#: them, simulate stopping at each: their states agree to ~1e-10 relative (measured 8e-11); 1e-7
#: leaves three decades for the machine and still fails any wrong mode, sign or gain.
AGREE_RTOL = 1e-7
SOLVE_IVP = dict(solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-13))


@pytest.fixture(scope="module")
def two_chains():
    system = SwitchedLinearSystem.from_arrays(modes=[([[0, 1, 0], [0, 0, 2], [0, 0, 0]], [[0], [0], [1]]),
                                                     ([[0, 2, 0], [0, 0, 1], [0, 0, 0]], [[0], [0], ["1/2"]])])
    # mu = -0.2: finite time, but the state stays far from the non-Lipschitz origin over 1.5 s
    return system, design(system, mu=-0.2, rho=1.0, certify=False)


def at(res, T):
    """The run's states at the times T (t_eval points; a switching instant's last sample, the new segment's start)."""
    return res.x[[np.nonzero(res.t == t)[0][-1] for t in T]].T


def test_the_closed_loop_nlsys_matches_simulate(two_chains):
    system, d = two_chains
    for signal in (PeriodicSwitching(period=0.5, n_modes=2), RandomDwellSwitching(min_dwell=0.2, n_modes=2, seed=3)):
        T = np.linspace(0, 1.5, 31)
        cl = d.closed_loop_nlsys(signal)
        assert (cl.ninputs, cl.noutputs, cl.nstates) == (1, 4, 3) and cl.output_labels[-1] == "u[0]"
        theirs = control.input_output_response(cl, T, 0, [1, 0, -1], **SOLVE_IVP)
        ours = simulate(system, d.controller(), x0=[1, 0, -1], t_final=1.5, switching=signal, t_eval=T, rtol=1e-11)
        scale = np.max(np.abs(ours.x))
        assert np.max(np.abs(theirs.states - at(ours, T))) <= AGREE_RTOL * scale
        u = np.array([d.controller()(x, int(signal.schedule(2.0).mode_at(t))) for x, t in zip(theirs.states.T, T)])
        np.testing.assert_allclose(theirs.outputs[3], u[:, 0], rtol=0, atol=1e-12 * np.max(np.abs(u)))


def test_the_controller_nlsys_interconnects_with_a_plant(two_chains):
    """A one-mode design: the controller's nlsys closed around python-control's StateSpace of the plant
    (signals connected by name) gives simulate's trajectory; the mode input is an external input, 0."""
    system = SwitchedLinearSystem.from_statespace(control.ss([[0, 1], [0, 0]], [[0], [1]], np.eye(2), 0))
    d = design(system, mu=-0.2, rho=1.0, certify=False)
    plant = control.ss(system.A[0], system.B[0], np.eye(2), np.zeros((2, 1)), inputs="u[0]",
                       outputs=["x[0]", "x[1]"], states=["p[0]", "p[1]"], name="plant")
    ctrl = d.to_nlsys(name="ctrl")
    assert ctrl.input_labels == ["x[0]", "x[1]", "sigma"] and ctrl.output_labels == ["u[0]"] and ctrl.nstates == 0
    loop = control.interconnect([plant, ctrl], inputs="sigma", outputs=["x[0]", "x[1]"])
    T = np.linspace(0, 1.5, 16)
    theirs = control.input_output_response(loop, T, 0, [1, -1], **SOLVE_IVP)
    ours = simulate(system, d.controller(), x0=[1, -1], t_final=1.5, t_eval=T, rtol=1e-11)
    assert np.max(np.abs(theirs.outputs - at(ours, T))) <= AGREE_RTOL * np.max(np.abs(ours.x))
    with pytest.raises(ModelError, match="not a mode index"):
        control.input_output_response(loop, T, 0.5, [1, -1])


def test_a_run_as_time_response_data(two_chains):
    system, d = two_chains
    res = simulate(system, d.controller(), x0=[1, 0, 0], t_final=2.0, switching=PeriodicSwitching(period=0.5, n_modes=2))
    tr = res.to_time_response()
    S = res.t.size
    assert isinstance(tr, control.TimeResponseData) and tr.time.shape == (S,)
    assert tr.states.shape == (3, S) and tr.outputs.shape == (4, S)  # python-control's layout: signals as rows
    np.testing.assert_array_equal(tr.states, res.x.T)
    np.testing.assert_array_equal(tr.outputs[3], res.u[:, 0])
    assert tr.output_labels == ["x[0]", "x[1]", "x[2]", "u[0]"] and tr.state_labels == ["x[0]", "x[1]", "x[2]"]
    assert tr.success == res.completed


def test_from_statespace_takes_one_system_or_a_list():
    ss = control.ss([[0, 1], [0, 0]], [[0], [1]], np.eye(2), 0)
    one, listed = SwitchedLinearSystem.from_statespace(ss), SwitchedLinearSystem.from_statespace([ss, ss])
    assert one.N == 1 and listed.N == 2 and one.modes[0].A_exact == listed.modes[1].A_exact
    with pytest.raises(ModelError, match="expected a control.StateSpace"):
        SwitchedLinearSystem.from_statespace([ss, "not a system"])


def test_t_eval_beyond_t_final_raises_as_scipy_does(two_chains):
    system, d = two_chains
    signal = PeriodicSwitching(period=0.5, n_modes=2)
    for t_eval in ([0.0, 1.0, 2.5], [-0.1, 1.0]):
        with pytest.raises(ModelError, match=r"not all within \[0, t_final\] = \[0, 2\]"):
            simulate(system, d.controller(), x0=[1, 0, 0], t_final=2.0, switching=signal, t_eval=t_eval)


def test_the_mode_clock_extends_its_schedule():
    clock = ModeClock(RandomDwellSwitching(min_dwell=0.1, n_modes=3, seed=5), n_modes=3, horizon=0.5)
    reference = RandomDwellSwitching(min_dwell=0.1, n_modes=3, seed=5).schedule(40.0)
    times = np.linspace(0, 39.9, 400)
    assert [clock(t) for t in times] == reference.mode_at(times).tolist() and clock.horizon >= 32
    with pytest.raises(ModelError, match="t >= 0"):
        clock(-1.0)


def test_ctrl_c_in_a_run_keeps_the_samples(two_chains):
    """A KeyboardInterrupt (Ctrl-C) raised inside the integration: RunInterrupted, still a
    KeyboardInterrupt, with the samples so far, consistent and marked incomplete."""
    system, d = two_chains
    law = d.controller()

    class Interrupting:
        calls = 0

        def __call__(self, x, sigma):
            self.calls += 1
            if self.calls == 400:
                raise KeyboardInterrupt
            return law(x, sigma)

        def lyapunov(self, x, sigma):
            return law.lyapunov(x, sigma)

    with pytest.raises(RunInterrupted) as caught:
        simulate(system, Interrupting(), x0=[1, 0, 0], t_final=5.0, switching=PeriodicSwitching(period=0.5, n_modes=2))
    res = caught.value.result
    assert isinstance(caught.value, KeyboardInterrupt) and res.stop_reason == "interrupted" and not res.completed
    assert res.t.size == res.x.shape[0] == res.sigma.size == res.V.size >= 2 and 0 < res.t[-1] < 5.0
    assert np.all(np.diff(res.t) >= 0) and "interrupted at t = " in res.message
