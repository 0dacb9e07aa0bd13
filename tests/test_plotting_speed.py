"""The faster figure path draws what the plain one draws: min/max decimation keeps every bin's extremes and the
data limits; ``save_figure`` (layout computed once) writes the PNG matplotlib's own ``savefig`` writes; the
rasterised capability mesh leaves the PNG unchanged. Truths: NumPy's own partition and Python's min/max per bin,
and the un-optimised matplotlib path on an identical figure."""
import io
import xml.etree.ElementTree as ET

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import spherectl as sc  # noqa: E402
from spherectl.plotting import (layout_once, minmax_decimate, plot_capability, plot_lambda_sweep,  # noqa: E402
                                plot_tracking, save_figure)
from spherectl.experiments import Case, CaseResult  # noqa: E402

DT = 1e-3


# --- minmax_decimate -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("n, max_points, seed", [(8001, 4000, 0), (1000, 10, 1), (97, 6, 2), (4001, 4000, 3),
                                                 (12345, 202, 4)])
def test_decimation_keeps_each_bins_min_and_max_and_the_endpoints(n, max_points, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    y = np.cumsum(rng.standard_normal(n)) + np.where(rng.random(n) < 0.01, 50.0, 0.0)  # walk with spikes
    xk, yk = minmax_decimate(t, y, max_points)
    assert xk.size <= max_points
    assert xk[0] == t[0] and xk[-1] == t[-1] and yk[0] == y[0] and yk[-1] == y[-1]
    idx = np.round(xk / DT).astype(int)
    assert np.all(np.diff(idx) > 0)                          # a subset, in time order
    np.testing.assert_array_equal(yk, y[idx])                # of the samples themselves
    n_bins = (max_points - 2) // 2
    for b in np.array_split(np.arange(n), n_bins):           # every bin's extremes are kept
        kept = set(idx[(idx >= b[0]) & (idx <= b[-1])])
        seg = y[b].tolist()
        assert b[0] + seg.index(max(seg)) in kept and b[0] + seg.index(min(seg)) in kept
    assert yk.max() == y.max() and yk.min() == y.min()


def test_decimation_is_a_no_op_for_short_series_or_none():
    t, y = np.arange(50.0), np.sin(np.arange(50.0))
    for mp in (None, 50, 1000):
        xk, yk = minmax_decimate(t, y, mp)
        np.testing.assert_array_equal(xk, t)
        np.testing.assert_array_equal(yk, y)


def test_decimation_keeps_nan_samples_so_a_gap_stays_a_gap():
    t = np.arange(1000.0)
    y = np.sin(t / 30)
    y[400:403] = np.nan
    xk, yk = minmax_decimate(t, y, 40)
    np.testing.assert_array_equal(xk[np.isnan(yk)], [400.0, 401.0, 402.0])
    assert np.nanmax(yk) == np.nanmax(y) and np.nanmin(yk) == np.nanmin(y)


def test_decimation_refuses_bad_input():
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="max_points"):
        minmax_decimate(t, t, 3)
    with pytest.raises(TypeError, match="max_points"):
        minmax_decimate(t, t, 10.5)
    with pytest.raises(ValueError, match="1-D arrays of one length"):
        minmax_decimate(t, t[:5])
    with pytest.raises(ValueError, match="1-D arrays of one length"):
        minmax_decimate(t, np.ones((10, 3)))


# --- plotted figures keep the data's extents ------------------------------------------------------------------

@pytest.fixture(scope="module")
def resp():
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(np.radians(20.0), 4.0, dt=DT),
                          sc.controller("smc", dt=DT))
    return sc.simulate(loop, 0.4)


def test_decimated_tracking_lines_span_the_raw_data_and_give_the_same_axes(resp):
    raw = {"qd": np.degrees(sc.analysis.signal(resp, "qd")), "q": np.degrees(sc.analysis.signal(resp, "q")),
           "e": np.degrees(sc.analysis.signal(resp, "e")), "tau": sc.analysis.signal(resp, "tau") * 1e3}
    fast = plot_tracking(resp, max_points=40)
    full = plot_tracking(resp, max_points=None)
    t = resp.time
    for j in range(3):
        for k, names in enumerate((("qd", "q"), ("e",), ("tau",))):
            ax, ax_full = fast.axes[3 * j + k], full.axes[3 * j + k]
            for line, name in zip(ax.lines, names):
                x, y = line.get_data()
                assert 2 < len(x) <= 40 < len(t)
                assert (x.min(), x.max()) == (t.min(), t.max())
                assert (y.min(), y.max()) == (raw[name][:, j].min(), raw[name][:, j].max())
            assert ax.get_xlim() == ax_full.get_xlim() and ax.get_ylim() == ax_full.get_ylim()
            assert [tk.get_text() for tk in ax.get_yticklabels()] == [tk.get_text()
                                                                      for tk in ax_full.get_yticklabels()]
    # the zoom inset is never thinned: it shows every sample of its window
    (ins,) = fast.axes[2].child_axes
    (ins_full,) = full.axes[2].child_axes
    np.testing.assert_array_equal(ins.lines[0].get_ydata(), ins_full.lines[0].get_ydata())


def test_decimated_lambda_sweep_keeps_each_error_lines_extent(resp):
    res = [CaseResult(Case(f"lam{lam}", "smc", gains={"lam": lam}), resp, {"t_conv": 0.1})
           for lam in (5.0, 10.0)]
    en = np.maximum(np.degrees(np.max(np.abs(sc.analysis.signal(resp, "e")), axis=1)), 1e-8)
    fig = plot_lambda_sweep(res, max_points=30)
    for line in fig.axes[0].lines[:2]:
        x, y = line.get_data()
        assert len(x) <= 30 and (x[0], x[-1]) == (resp.time[0], resp.time[-1])
        assert (y.min(), y.max()) == (en.min(), en.max())
    assert fig.axes[0].get_ylim() == plot_lambda_sweep(res, max_points=None).axes[0].get_ylim()


# --- one layout for every format -----------------------------------------------------------------------------

def _figure_with_everything():
    """Constrained layout, suptitle, a titled inset, a colorbar: what the spherectl figures use."""
    fig = Figure(figsize=(7, 4), layout="constrained")
    a, b = fig.subplots(1, 2)
    t = np.linspace(0, 1, 200)
    a.plot(t, 1e-4 * np.sin(9 * t))          # a y offset text ("1e-4") next to a title
    a.set_title("left")
    ins = a.inset_axes([0.55, 0.55, 0.4, 0.4])
    ins.plot(t[:20], t[:20] ** 2)
    ins.set_title("zoom", fontsize=7)
    m = b.pcolormesh(np.outer(t[:30], t[:40]))
    fig.colorbar(m, ax=b, label="value (1)")
    b.set_title("right")
    fig.suptitle("a figure")
    return fig


def _png_pixels(fig, **kw):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, **kw)
    buf.seek(0)
    return mpimg.imread(buf)


def test_layout_once_draws_the_png_matplotlib_draws():
    ref = _figure_with_everything()
    plain, plain_relaid = _png_pixels(ref), _png_pixels(ref)   # matplotlib's 1st and 2nd layout of one figure
    fig = _figure_with_everything()
    with layout_once(fig, 110):
        fast = _png_pixels(fig)
        fast_again = _png_pixels(fig)
    np.testing.assert_array_equal(fast, plain)
    np.testing.assert_array_equal(fast_again, plain)
    # the figure is as it was: its engine lays it out again on the next draw, titles placed automatically
    assert type(fig.get_layout_engine()).__name__ == "ConstrainedLayoutEngine"
    assert fig.get_dpi() == Figure().get_dpi()
    assert all(ax._autotitlepos is not False for ax in fig.axes)
    np.testing.assert_array_equal(_png_pixels(fig), plain_relaid)


def test_layout_once_positions_are_the_layout_engines():
    ref = _figure_with_everything()
    ref.savefig(io.BytesIO(), format="png", dpi=110)       # constrained layout at 110 dpi
    fig = _figure_with_everything()
    with layout_once(fig, 110):
        for a, b in zip(fig.axes, ref.axes):
            np.testing.assert_array_equal(a.get_position(original=True).bounds, b.get_position(original=True).bounds)


def test_save_figure_writes_every_format_with_the_plain_png(tmp_path):
    paths = save_figure(_figure_with_everything(), tmp_path / "f", dpi=110)
    assert paths == [str(tmp_path / "f.png"), str(tmp_path / "f.svg")]
    np.testing.assert_array_equal(mpimg.imread(paths[0]), _png_pixels(_figure_with_everything()))
    svg = ET.parse(paths[1]).getroot()
    assert svg.tag.endswith("svg")
    text = (tmp_path / "f.svg").read_text()
    for s in ("a figure", "left", "right", "zoom", "value (1)"):  # text drawn as paths, named in comments
        assert f"<!-- {s} -->" in text
    with pytest.raises(TypeError, match="formats"):
        save_figure(_figure_with_everything(), tmp_path / "g", formats="png")
    with pytest.raises(ValueError, match="dpi"):
        save_figure(_figure_with_everything(), tmp_path / "g", dpi=0)
    with pytest.raises(TypeError, match="Figure"):
        with layout_once("not a figure", 100):
            pass


def test_save_figure_without_a_layout_engine(tmp_path):
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot([0, 1], [0, 1])
    (png,) = save_figure(fig, tmp_path / "h", formats=("png",), dpi=80)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    buf.seek(0)
    np.testing.assert_array_equal(mpimg.imread(png), mpimg.imread(buf))
    assert fig.get_layout_engine() is None


# --- the capability map: rasterised in vector output only ------------------------------------------------------

def test_capability_mesh_is_an_image_in_svg_and_unchanged_in_png(tmp_path):
    cap = sc.torque_capability(n_tilt=5, n_azimuth=12, spins=2)
    fig = plot_capability(cap)
    mesh = next(c for c in fig.axes[0].collections if type(c).__name__ == "QuadMesh")
    assert mesh.get_rasterized()
    save_figure(fig, tmp_path / "cap", dpi=110)
    svg = (tmp_path / "cap.svg").read_text()
    assert "<image" in svg and "linearGradient" not in svg       # no per-triangle gradients
    vector = plot_capability(cap)
    next(c for c in vector.axes[0].collections if type(c).__name__ == "QuadMesh").set_rasterized(False)
    np.testing.assert_array_equal(mpimg.imread(tmp_path / "cap.png"), _png_pixels(vector))
