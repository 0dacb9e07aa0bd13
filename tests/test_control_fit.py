"""python-control fit (issue 25): a Controller in control.interconnect, resp.plot(), loop.params, find_eqpt."""
import control
import matplotlib
import numpy as np
import pytest

import spherectl as sc
from spherectl.analysis.linear import hold_reference

matplotlib.use("Agg")
DT = 1e-3


def _parts(name="smc-bl"):
    return (sc.spherical_motor(dt=DT), sc.references.circle(np.radians(20), 4.0, dt=DT),
            sc.controller(name, dt=DT), sc.controllers.torque_saturation(dt=DT))


@pytest.mark.parametrize("name", ["smc-bl", "proposed"])
def test_controller_goes_straight_into_interconnect(name):
    plant, ref, ctrl, act = _parts(name)
    assert "q[0]" in ctrl.input_labels and "tau_cmd[2]" in ctrl.output_labels
    kw = dict(inplist=[], outlist=["motor.q[0]", "motor.q[1]"], check_unused=False)
    mine = control.interconnect([plant, ref, ctrl, act], **kw)
    theirs = control.interconnect([plant, ref, *ctrl.blocks, act], **kw)
    loop = sc.closed_loop(plant, ref, ctrl)
    x0 = dict(zip(loop.state_labels, sc.sim.initial_state(loop)))

    def start(sys):  # the loop's initial state, by state name (interconnect prefixes nested names)
        return [next(v for k, v in x0.items() if lab == k or lab.endswith("_" + k)) for lab in sys.state_labels]
    t = np.arange(0, 0.06, DT)
    a = control.input_output_response(mine, t, 0, start(mine))
    b = control.input_output_response(theirs, t, 0, start(theirs))
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=0, atol=1e-12)
    ref_q = sc.simulate(loop, t[-1], method="fused")
    np.testing.assert_allclose(a.outputs, [sc.analysis.signal(ref_q, "q")[:, 0], sc.analysis.signal(ref_q, "q")[:, 1]],
                               rtol=0, atol=1e-12)
    assert a.outputs.shape == (2, t.size) and np.all(np.isfinite(a.outputs))


def test_resp_plot_is_the_tracking_figure_and_python_control_is_reachable():
    plant, ref, ctrl, _ = _parts()
    resp = sc.simulate(sc.closed_loop(plant, ref, ctrl), 0.05)
    fig = resp.plot()
    assert isinstance(fig, matplotlib.figure.Figure) and len(fig.axes) <= 10  # 3 x 3 grid (+ zoom inset)
    assert {ax.get_ylabel() for ax in fig.axes} >= {"alpha (deg)"} or any("deg" in ax.get_ylabel() for ax in fig.axes)
    cp = resp.plot(kind="control")
    assert cp.axes.size == len(resp.output_labels)  # python-control's own plot: one axis per output
    cp = resp.plot(overlay_signals=True)  # a python-control argument alone selects python-control's plot
    assert cp.axes.size == 1
    with pytest.raises(ValueError, match="kind must be"):
        resp.plot(kind="3d")
    matplotlib.pyplot.close("all")


def test_loop_params_list_the_gains_read_only_and_are_a_no_op_when_passed_back():
    plant, ref, _, _ = _parts()
    ctrl = sc.controller("smc-bl", dt=DT, K=0.01, lam=25.0)
    loop = sc.closed_loop(plant, ref, ctrl)
    p = loop.params
    np.testing.assert_array_equal(p["switching.K"], [0.01] * 3)
    np.testing.assert_array_equal(p["surface.lam"], [25.0] * 3)
    assert "motor.dt" not in p and "lam" not in p  # no structural fields; block by block
    with pytest.raises(TypeError):
        p["switching.K"] = 1.0
    t = np.arange(0, 0.03, DT)
    x0 = sc.sim.initial_state(loop)
    with_listing = control.input_output_response(loop, t, 0, x0)
    other = control.input_output_response(loop, t, 0, x0, params={"switching.K": 0.02})
    assert not np.allclose(with_listing.outputs, other.outputs)  # params= still changes a gain
    np.testing.assert_allclose(with_listing.outputs, sc.simulate(loop, t[-1], method="fused").outputs, atol=1e-12)


def test_find_eqpt_from_0p01_rad_off_finds_the_held_orientation_or_says_it_failed():
    q = np.array([0.1, 0.2, 0.0])
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), hold_reference(q, dt=DT), sc.controller("proposed", dt=DT))
    x_eq = sc.sim.initial_state(loop)  # truth: the plant at rest on the held orientation
    i = loop.state_labels.index("motor_alpha")
    x1 = x_eq.copy()
    x1[i:i + 3] += 0.01
    xe, ue, res = control.find_eqpt(loop, x1, [], return_result=True)
    assert res.success
    np.testing.assert_allclose(xe[i:i + 6], x_eq[i:i + 6], atol=1e-5)
    # smc-bl: 0.01 rad off is outside the boundary layer (|S| > phi), where the switching torque is constant
    # and the residual has no slope in the angles; python-control's root finder then reports the failure
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), hold_reference(q, dt=DT), sc.controller("smc-bl", dt=DT))
    x1 = sc.sim.initial_state(loop) + np.r_[0.01, 0.01, 0.01, 0, 0, 0]
    xe, ue, res = control.find_eqpt(loop, x1, [], return_result=True)
    ok = res.success and np.allclose(xe[:3], q, atol=1e-6)
    assert ok or (not res.success and res.message)
    xe, ue = control.find_eqpt(loop, x1, [])
    assert ok or xe is None  # without return_result python-control returns no point on failure


def test_passing_the_listing_back_changes_nothing_where_holders_of_a_shared_gain_differ():
    """Computed torque: the surface holds lam = 20, the law's kd (declared as sharing 'lam') holds 2 zeta omega."""
    from spherectl.analysis.linear import closed_loop_poles
    from spherectl.controllers.presets import HAND_GAINS

    loop = sc.closed_loop(sc.spherical_motor(), hold_reference(np.zeros(3)), sc.controller("ctc", **HAND_GAINS["ctc"]))
    p = closed_loop_poles(loop)
    assert np.max(p.real) == pytest.approx(-20.0, rel=1e-6)  # every pole at -omega with an exact model
    np.testing.assert_allclose(np.sort_complex(closed_loop_poles(loop)), np.sort_complex(
        np.linalg.eigvals(control.linearize(loop, sc.sim.initial_state(loop), [], params=dict(loop.params)).A)))
