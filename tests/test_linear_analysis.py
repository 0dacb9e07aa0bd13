"""Linearised loop analysis against closed-form closed-loop poles."""
import control
import numpy as np
import pytest

import spherectl as sc
from spherectl.analysis.linear import (
    axis_margins, closed_loop_poles, hold_reference, linearize_loop, loop_transfer, pole_scan,
)
from spherectl.motor import inertia_matrix

pytestmark = pytest.mark.usefixtures("hand_gains")  # expected values derived for the hand-set gains


def continuous_circle_loop(name, **gains):
    p = sc.MotorParams.default()
    return sc.closed_loop(sc.spherical_motor(p), sc.references.circle(np.radians(20), 4.0), sc.controller(name, p, **gains))


@pytest.mark.parametrize("t", [0.0, 0.7, 2.9])
def test_computed_torque_poles_are_the_designed_outer_loop(t):
    # exact model: e'' + 2 zeta omega e' + omega^2 e = 0 on every axis -> six poles at -omega
    poles = closed_loop_poles(continuous_circle_loop("ctc", omega=15.0, zeta=1.0), t=t)
    assert poles.shape == (6,)
    np.testing.assert_allclose(poles.real, -15.0, atol=1e-3)  # double poles: ~sqrt(eps) split
    np.testing.assert_allclose(poles.imag, 0.0, atol=1e-3)


def test_boundary_layer_smc_poles_inside_the_layer():
    # H S' = -(K/phi) S inside the layer and e' = -lam e + S: poles -lam (x3) and eig(-H^-1 K/phi)
    lam, K, phi = 12.0, 0.004, 0.05
    loop = continuous_circle_loop("smc-bl", lam=lam, K=K, phi=phi)
    t = 1.3
    poles = np.sort_complex(closed_loop_poles(loop, t=t))
    qd = sc.references.circle(np.radians(20), 4.0).kernel.evaluate(np.array([t]))[0, :3]
    H = inertia_matrix(qd, sc.MotorParams.default())
    expected = np.sort_complex(np.r_[np.full(3, -lam), np.linalg.eigvals(-np.linalg.inv(H) * K / phi)].astype(complex))
    np.testing.assert_allclose(poles, expected, rtol=1e-5, atol=1e-6)


def test_linearised_loop_keeps_signal_names():
    lin = linearize_loop(continuous_circle_loop("pid"), t=0.5)
    assert "q[0]" in lin.output_labels and "tau_cmd[2]" in lin.output_labels
    assert "motor_alpha" in lin.state_labels and "pid_int[0]" in lin.state_labels  # python-control prefixes


def test_loop_transfer_closes_back_to_the_loop_poles():
    p = sc.MotorParams.default()
    plant, ref = sc.spherical_motor(p), sc.references.circle(np.radians(20), 4.0)
    ctrl = sc.controller("pid", p)
    T = loop_transfer(plant, ref, ctrl, t=0.4)
    assert T.input_labels == [f"tau_in[{i}]" for i in range(3)]
    closed = control.feedback(T, np.eye(3), sign=+1)
    ref_poles = closed_loop_poles(sc.closed_loop(plant, ref, ctrl), t=0.4)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(closed.A)), np.sort_complex(ref_poles), rtol=1e-6, atol=1e-6)
    margins = axis_margins(T)
    assert len(margins) == 3
    for m in margins:
        assert m["pm"] > 20.0  # the default PID is well damped
    # at the reference start, axes 0 and 1 carry the same inertia scale -> similar crossovers
    assert margins[0]["wcp"] > 0


def test_pole_scan_ctc_is_orientation_independent_pid_is_not():
    p = sc.MotorParams.default()
    grid = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0], [-0.5, 0.9, 1.0]])
    ctc = pole_scan(lambda q: sc.closed_loop(sc.spherical_motor(p), hold_reference(q), sc.controller("ctc", p)), grid)
    np.testing.assert_allclose(ctc["spectral"], -20.0, atol=1e-3)
    pid = pole_scan(lambda q: sc.closed_loop(sc.spherical_motor(p), hold_reference(q), sc.controller("pid", p)), grid)
    assert np.ptp(pid["spectral"]) > 1e-3  # H(q) changes the PID loop's poles with orientation
    assert np.all(pid["spectral"] < 0)


def test_computed_torque_margins_match_the_analytic_return_ratio():
    # exact model: broken at the plant input, every axis sees L(s) = (kd s + kp) / s^2
    kp, kd = 400.0, 40.0
    T = loop_transfer(sc.spherical_motor(), hold_reference([0.2, -0.1, 0.0]), sc.controller("ctc", omega=20.0))
    wc = np.sqrt((kd**2 + np.sqrt(kd**4 + 4 * kp**2)) / 2)  # |L(j wc)| = 1
    for m in axis_margins(T):
        assert m["gm"] == np.inf  # phase never crosses -180 deg above DC
        assert m["wcp"] == pytest.approx(wc, rel=1e-6)
        assert m["pm"] == pytest.approx(np.degrees(np.arctan2(kd * wc, kp)), abs=1e-6)


class _LinearFIS:
    """A stand-in 'FIS' that is exactly the plane 30 e + 5 edot on the paper's universes."""

    input_ranges = [(-1.0, 1.0), (-6.0, 6.0)]
    output_range = (-85.0, 85.0)

    def __call__(self, e, edot):
        return 30.0 * np.asarray(e) + 5.0 * np.asarray(edot)


def test_fuzzy_plane_recovers_an_exact_plane_and_smooth_part_is_linearisable():
    from spherectl.analysis.linear import fuzzy_plane, smooth_part

    blk = sc.controllers.fuzzy_equivalent(_LinearFIS(), e_max=0.01, edot_max=0.5, tau_max=0.0085)
    Kp, Kd = fuzzy_plane(blk)
    np.testing.assert_allclose(Kp, 30.0 * 1e-4 * 100, rtol=1e-12)   # k_u * 30 * k_e, k_u = 0.0085/85
    np.testing.assert_allclose(Kd, 5.0 * 1e-4 * 12, rtol=1e-12)     # k_u * 5 * k_d, k_d = 6/0.5
    sm = smooth_part(sc.controller("proposed", dt=1e-3))
    assert all(type(b).__name__ == "StateSpace" for b in sm.blocks if b.name == "equivalent")
    assert sm.block("switching").kernel.law == "sat"


# The sampled-loop caps of the fuzzy scaling keep even the hand-set gains sane at 1 kHz (before them, the
# envelope's output edge made the hand-set FIS 4.3x too stiff: a pole at z = -1.80 at beta = 0.9 rad). The
# shipped tuned gains of every preset are checked in tests/test_tuning.py.
@pytest.mark.parametrize("name", ["proposed", "proposed-adaptive"])
def test_fuzzy_presets_smooth_parts_have_sane_margins_with_hand_gains(name):
    from spherectl.analysis.linear import preset_margins

    m = preset_margins(name)
    assert m["min_pm"] > 45.0 and m["min_gm_up"] > 2.0
    assert m["max_radius"] <= 1.0 + 1e-9  # no unstable closed-loop pole at any default orientation


@pytest.mark.parametrize("dt", [0, 1e-3, True])
def test_batched_frequency_response_matches_python_control(dt):
    """_freq (one batched solve over all frequencies) equals python-control's own evaluation of the system."""
    from spherectl.analysis.linear import _freq

    rng = np.random.default_rng(3)
    A = rng.normal(size=(9, 9)) * (0.1 if dt else 1.0)
    sys = control.ss(A, rng.normal(size=(9, 1)), rng.normal(size=(1, 9)), [[0.3]], dt=dt)
    step = 1.0 if dt is True else float(dt)
    w = np.geomspace(1e-2, (np.pi / step) * 0.99 if dt else 1e4, 300)
    resp = control.frequency_response(sys, w)
    np.testing.assert_allclose(_freq(sys, w), np.squeeze(resp.complex), rtol=1e-9, atol=1e-12)


def test_smooth_part_uses_each_kernels_linear_standin_hook():
    # a block type defined here: smooth_part asks its kernel, it does not know the type
    import dataclasses

    import control

    from spherectl.analysis.linear import fuzzy_plane, smooth_part
    from spherectl.blocks import Kernel, make_block

    @dataclasses.dataclass(frozen=True)
    class Cubic(Kernel):
        g: float = 2.0

        def output(self, t, x, u):
            return self.g * u ** 3

        def linear_standin(self, block, *, fit=0.1):
            return control.ss([], [], [], 0.5 * np.eye(3), inputs=list(block.input_labels),
                              outputs=list(block.output_labels), name=block.name)

    blk = make_block(Cubic(), inputs=["S"], outputs=["tau_sw"], name="switching")
    ctrl = sc.controller("smc", dt=0)
    ctrl = sc.Controller("custom", tuple(blk if b.name == "switching" else b for b in ctrl.blocks), {}, ctrl.dt)
    sm = smooth_part(ctrl)
    np.testing.assert_array_equal(sm.block("switching").D, 0.5 * np.eye(3))
    assert sm.block("surface") is ctrl.block("surface")  # smooth kernels keep their block (hook returns None)
    with pytest.raises(TypeError, match="fuzzy equivalent"):
        fuzzy_plane(blk)
