"""Figure-label check (issue 25): titles inside the figure, every axis labelled with units, the ideal line drawn."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

import spherectl as sc  # noqa: E402
from spherectl.experiments import paper  # noqa: E402

DT = 1e-3


def _inside(fig, artist):
    """Whether a drawn text lies inside the figure canvas (not clipped at either end)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    bb, fb = artist.get_window_extent(r), fig.bbox
    return bb.x0 >= fb.x0 - 0.5 and bb.x1 <= fb.x1 + 0.5 and bb.y1 <= fb.y1 + 0.5


def _labelled(ax):
    labels = [ax.get_xlabel(), ax.get_ylabel()] + ([ax.get_zlabel()] if hasattr(ax, "get_zlabel") else [])
    return all(lab.strip() for lab in labels)


def test_shaft_path_title_fits_start_marker_on_top_and_z_label():
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.35, 4.0, dt=DT),
                          sc.controller("pid", dt=DT))
    long = "shaft tip on the sphere, Fig. 1: proposed on the nominal plant, 20 deg circle with period 4 s, 1 kHz"
    fig = sc.plotting.plot_shaft_path(sc.simulate(loop, 0.05), title=long)
    ax = fig.axes[0]
    assert fig._suptitle is not None and _inside(fig, fig._suptitle)
    assert fig._suptitle.get_text().replace("\n", " ") == long
    assert ax.get_zlabel() and _inside(fig, ax.zaxis.label)
    start = next(c for c in ax.collections if c.get_label() == "start")
    assert start.get_zorder() > max(line.get_zorder() for line in ax.lines)


def test_lambda_sweep_draws_the_ideal_ln10_over_lambda(hand_gains):
    lams = (5.0, 20.0)
    from spherectl.experiments.scenario import run

    res = [run(s) for s in paper.lambda_scenarios("smc-bl", lams, T=0.6)]
    fig = sc.plotting.plot_lambda_sweep(res)
    b = fig.axes[1]
    ideal = next(line for line in b.lines if "ideal" in line.get_label())
    assert ideal.get_label() == "ideal ln(10)/lambda"
    x, y = ideal.get_data()
    np.testing.assert_allclose(y, np.log(10) / x, rtol=1e-12)  # 5 deg into 0.5 deg: ln(10)/lambda
    assert all(_labelled(ax) for ax in fig.axes) and "(s)" in b.get_ylabel() and "(1/s)" in b.get_xlabel()


def test_fis_surface_says_normalised_and_gives_units(tmp_path):
    from spherectl.experiments.reproduce_tasks import label_fis_surface

    fig = sc.fuzzy.plot_surface(sc.fuzzy.paper_fis(), kind="3d", n=11)
    fig = fig if hasattr(fig, "savefig") else fig.figure
    ax = fig.axes[0]
    label_fis_surface(ax, "paper FIS")
    assert _labelled(ax)
    assert "normalised" in ax.get_title() and "normalised" in ax.get_xlabel()
    assert "rad" in ax.get_xlabel() and "rad/s" in ax.get_ylabel() and "N m" in ax.get_zlabel()


def test_tracking_figure_axes_have_units():
    loop = sc.closed_loop(sc.spherical_motor(dt=DT), sc.references.circle(0.35, 4.0, dt=DT),
                          sc.controller("pid", dt=DT))
    fig = sc.plotting.plot_tracking(sc.simulate(loop, 0.05), title="pid")
    main = [ax for ax in fig.axes if ax.get_ylabel()]
    assert len(main) >= 3 and all("(" in ax.get_ylabel() for ax in main)
