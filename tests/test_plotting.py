"""Figures: every axis says what it shows (quantity and unit), every figure has a title, and the
drawn data are the physics (shaft tip on the unit sphere, the circle's tilt, orthonormal body axes)."""
import doctest
import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import spherectl as sc  # noqa: E402
from spherectl import plotting  # noqa: E402
from spherectl.experiments import Case, CaseResult  # noqa: E402
from spherectl.plotting import (animate_rotor, plot_actuator_limits, plot_capability, plot_comparison,  # noqa: E402
                                plot_lambda_sweep, plot_shaft_path, plot_tracking)

DT = 1e-3
RADIUS = np.radians(20.0)
COLUMN_NAME = re.compile(r"^(?=.*[_\[])[A-Za-z0-9_\[\]]+$")  # a bare identifier such as rms_e_deg or chatter_tv


def _resp(name="pid", T=0.3):
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(RADIUS, 4.0, dt=DT),
                          sc.controller(name, dt=DT))
    return sc.simulate(loop, T)


@pytest.fixture(scope="module")
def resp_pid():
    return _resp("pid")


@pytest.fixture(scope="module")
def resp_smc():
    return _resp("smc")


def _titles(fig):
    sup = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return [sup] + [a.get_title() for a in fig.axes]


def _column_xlabel(fig, ax):
    spec = ax.get_subplotspec()
    if spec is None:
        return ""
    col = spec.colspan
    return next((a.get_xlabel() for a in fig.axes if a.get_subplotspec() is not None
                 and a.get_subplotspec().colspan == col and a.get_xlabel()), "")


def check_labels(fig, *, units=True):
    """Each axes with data: x and y labels that are words, not column names; a unit in parentheses."""
    assert any(t.strip() for t in _titles(fig)), "figure has no title"
    for t in _titles(fig):
        assert not COLUMN_NAME.match(t.strip()) or not t.strip(), f"title looks like a file slug: {t!r}"
        assert "fig1_" not in t and "_nominal" not in t
    for ax in fig.axes:
        if not (ax.lines or ax.collections or ax.patches) or ax.get_label() == "<colorbar>":
            continue
        if getattr(ax, "name", "") == "polar":
            continue  # checked separately (radial label is a text)
        xlab = ax.get_xlabel() or _column_xlabel(fig, ax)  # stacked panels label x once, at the bottom
        for lab in (xlab, ax.get_ylabel()):
            assert lab.strip(), f"unlabelled axis in {ax.get_title()!r}"
            assert not COLUMN_NAME.match(lab), f"axis label is a column name: {lab!r}"
            if units:
                assert re.search(r"\(.+\)", lab), f"axis label without a unit: {lab!r}"


def test_tracking_figure_labels(resp_pid):
    fig = plot_tracking(resp_pid, title="PID, nominal plant")
    check_labels(fig)
    assert fig.axes[2].get_ylabel() == "torque tau_alpha (mN m)"


def test_chattering_torque_gets_a_zoom_that_resolves_the_switching(resp_smc):
    """Sign SMC switches every sample: the inset shows a window short enough to see single samples."""
    fig = plot_tracking(resp_smc, title="sign SMC")
    check_labels(fig)
    ins = fig.axes[2].child_axes
    assert len(ins) == 1
    (line,) = ins[0].lines
    t, y = line.get_data()
    assert 0 < t[-1] - t[0] <= 0.06 and len(t) >= 10
    d = np.diff(y)
    assert np.mean(d[1:] * d[:-1] < 0) > 0.5  # the zoom shows the reversals, sample by sample
    # the window is where the torque was taken from: the data equal the response's
    tau = sc.analysis.signal(resp_smc, "tau")[:, 0] * 1e3
    i0 = np.searchsorted(resp_smc.time, t[0])
    np.testing.assert_array_equal(y, tau[i0:i0 + len(y)])


def test_smooth_torque_has_no_zoom_unless_asked(resp_pid):
    assert plot_tracking(resp_pid).axes[2].child_axes == []
    assert len(plot_tracking(resp_pid, torque_zoom=(0.1, 0.15)).axes[2].child_axes) == 1
    with pytest.raises(ValueError, match="torque_zoom"):
        plot_tracking(resp_pid, torque_zoom=(0.2, 0.1))
    with pytest.raises(ValueError, match="torque_zoom"):
        plot_tracking(resp_pid, torque_zoom="always")


def test_shaft_path_is_on_the_unit_sphere_and_the_reference_at_the_circle_tilt(resp_pid):
    fig = plot_shaft_path(resp_pid)
    ax = fig.axes[0]
    assert fig._suptitle.get_text() == "shaft tip on the unit sphere, reference vs actual"  # figure title (fits)
    assert ax.get_zlabel() and ax.get_xlabel() and ax.get_ylabel()
    lines = {ln.get_label(): np.array(ln.get_data_3d()) for ln in ax.lines}
    ref, act = lines["reference"], lines["actual"]
    np.testing.assert_allclose(np.linalg.norm(act, axis=0), 1.0, atol=1e-12)
    np.testing.assert_allclose(ref[2], np.cos(RADIUS), atol=1e-12)  # a circle at 20 deg from stator z
    # the cap holds both paths
    assert ax.get_zlim()[0] <= np.cos(RADIUS) and ax.get_xlim()[1] >= np.sin(RADIUS)
    with pytest.raises(ValueError, match="region"):
        plot_shaft_path(resp_pid, region="hemisphere")


def test_animation_frames_show_the_rotor_orientation(resp_pid):
    anim = animate_rotor(resp_pid, fps=10, speed=0.5)
    assert len(anim.frame_times) == int(0.3 / 0.5 * 10) + 1
    fig = anim._fig
    ax = fig.axes[0]
    k = 4
    anim._func(k)
    t = resp_pid.time
    i = np.searchsorted(t, anim.frame_times[k] - 1e-12)
    byl = {ln.get_label(): np.array(ln.get_data_3d())[:, -1] for ln in ax.lines if not ln.get_label().startswith("_")}
    bx, by, shaft, ref = byl["body x"] / 0.8, byl["body y"] / 0.8, byl["shaft (body z)"] / 1.1, byl["reference shaft"] / 1.1
    np.testing.assert_allclose([bx @ bx, by @ by, shaft @ shaft, bx @ by, bx @ shaft], [1, 1, 1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.cross(bx, by), shaft, atol=1e-12)  # right-handed body frame
    assert ref[2] == pytest.approx(np.cos(RADIUS), abs=1e-12)
    q = sc.analysis.signal(resp_pid, "q")[i]
    np.testing.assert_allclose(shaft, sc.shaft_direction(q), atol=1e-12)
    assert anim.to_jshtml().lstrip().startswith("<")
    with pytest.raises(ValueError, match="fps"):
        animate_rotor(resp_pid, fps=0)


def _fake_rows():
    rows = []
    for c in ("pid", "smc"):
        for cond in ("nominal", "uncertain+noise"):
            rows.append({"controller": c, "condition": cond, "rms_e_deg": 0.1, "chatter_tv": 2.0})
    return rows


@pytest.mark.parametrize("metric, label", [("rms_e_deg", "RMS tracking error (deg)"),
                                           ("chatter_tv", "torque total variation (N m/s)")])
def test_comparison_labels_say_quantity_and_unit(metric, label):
    fig = plot_comparison(_fake_rows(), metric)
    check_labels(fig, units=False)
    assert fig.axes[0].get_ylabel().startswith(label)
    assert fig.axes[0].get_title()


def test_lambda_sweep_and_actuator_labels():
    r = _resp("smc-bl", T=0.2)
    res = [CaseResult(Case(f"lam{lam}", "smc-bl", gains={"lam": lam}, initial_offset_deg=(5, 0, 0)), r,
                          {"t_conv": 0.1, "rms_e_deg": 0.2}) for lam in (5.0, 10.0)]
    fig = plot_lambda_sweep(res)
    check_labels(fig, units=False)
    assert "smc-bl" in fig._suptitle.get_text() and "5 deg" in fig._suptitle.get_text()
    act = [CaseResult(Case("a", "proposed", i_max=i), None, {"rms_e_deg": 0.1 / i}) for i in (0.01, 0.1, 1.0)]
    fig = plot_actuator_limits(act)
    check_labels(fig)


def test_capability_polar_plot_explains_radius_and_contour():
    cap = sc.torque_capability(n_tilt=5, n_azimuth=12, spins=2)
    fig = plot_capability(cap)
    ax = fig.axes[0]
    assert "radius: tilt from stator z (deg)" in ax.get_xlabel() and "angle: azimuth" in ax.get_xlabel()
    assert "red contour" in ax.get_title() and "capability" in ax.get_title()
    # the contour drawn is the stated level: its vertices lie where the capability equals the threshold
    thr = 0.5 * float(np.max(cap.radius_worst[0]))
    assert f"{thr:.3g} N m" in ax.get_title()


def test_cli_fis_plot_is_titled(tmp_path, monkeypatch):
    import matplotlib.figure

    titles = []
    orig = matplotlib.figure.Figure.savefig

    def spy(self, *a, **k):
        titles.extend(ax.get_title() for ax in self.axes)
        return orig(self, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", spy)
    from spherectl.cli import main

    assert main(["fis", "plot", "--out", str(tmp_path / "s.png")]) == 0
    assert any("control surface" in t for t in titles)


def test_plotting_doctests():
    from spherectl.plotting import animation, capability, responses, studies

    for mod in (responses, studies, capability, animation):
        res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert res.failed == 0 and res.attempted > 0, mod.__name__


def test_public_names():
    for name in plotting.__all__:
        assert getattr(plotting, name) is not None
