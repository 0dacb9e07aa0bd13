"""Figure benchmarks (pytest-benchmark): the figures of ``spherectl reproduce``, built and saved as PNG + SVG,
by the plain path (every sample drawn, ``fig.savefig`` per format: a layout draw and a layout per format, the
capability mesh as SVG gradients) and by the fast one (:func:`~spherectl.plotting.minmax_decimate` on long
lines, :func:`~spherectl.plotting.save_figure` laying the figure out once, the mesh rasterised in SVG). Run:

    PYTHONPATH=. python -m pytest benchmarks/bench_figures.py --benchmark-only -q \
        --benchmark-group-by=group --benchmark-columns=min,mean,rounds

Each figure's two paths sit side by side in one group, on the same data; the fast path's speed-up over the
plain one is in ``extra_info`` (a ratio measured in one session: the machine may be loaded).
"""
import matplotlib
import pytest

matplotlib.use("Agg")

from spherectl.experiments.paper import FIGURES, LAMBDAS, convergence_evidence, lambda_scenarios, run_table  # noqa
from spherectl.experiments.scenario import run  # noqa: E402
from spherectl.motor import torque_capability  # noqa: E402
from spherectl.plotting import plot_capability, plot_lambda_sweep, plot_tracking, save_figure, scenario_title  # noqa

DPI = 130


@pytest.fixture(scope="module")
def inputs():
    """The reproduce inputs of three figures: an 8 s run at 1 kHz (8001 samples a line), a lambda sweep, a map."""
    sc = FIGURES["fig2_smc_uncertain_noise"]
    tracking = run(sc.replace(T=8.0, t_start=4.0))
    sweep = run_table(lambda_scenarios("smc-bl", LAMBDAS, T=4.0))
    for r in sweep:
        r.metrics.update(convergence_evidence(r))
    return {"tracking": (tracking.response, f"Fig. 2: {scenario_title(sc)}"), "lambda_sweep": sweep,
            "capability": torque_capability(n_tilt=13, n_azimuth=36, spins=9)}


def _build(name, data, fast):
    thin = {} if fast else {"max_points": None}
    if name == "tracking":
        resp, title = data["tracking"]
        return plot_tracking(resp, title=title, **thin)
    if name == "lambda_sweep":
        return plot_lambda_sweep(data["lambda_sweep"], **thin)
    fig = plot_capability(data["capability"])
    if not fast:
        for c in fig.axes[0].collections:
            c.set_rasterized(False)
    return fig


def _plain_save(fig, stem):
    """``save_figure`` before the fast path: one ``savefig`` per format, each laying the figure out again."""
    for fmt in ("png", "svg"):
        fig.savefig(f"{stem}.{fmt}", dpi=DPI)


def _make_and_save(names, data, fast, stem):
    for name in names:
        fig = _build(name, data, fast)
        if fast:
            save_figure(fig, f"{stem}_{name}", dpi=DPI)
        else:
            _plain_save(fig, f"{stem}_{name}")


RESULTS = {}


def _bench(benchmark, names, path, inputs, tmp_path, group):
    fast = path == "fast"
    _make_and_save(names, inputs, fast, str(tmp_path / "warm"))          # font and mathtext caches
    benchmark.pedantic(_make_and_save, args=(names, inputs, fast, str(tmp_path / "f")), rounds=3, iterations=1,
                       warmup_rounds=0)
    RESULTS[(group, path)] = benchmark.stats.stats.min
    if path == "fast" and (group, "plain") in RESULTS:
        benchmark.extra_info["speedup_vs_plain"] = RESULTS[(group, "plain")] / RESULTS[(group, path)]


@pytest.mark.parametrize("path", ["plain", "fast"])
@pytest.mark.parametrize("name", ["tracking", "lambda_sweep", "capability"])
def test_figure(benchmark, inputs, tmp_path, name, path):
    benchmark.group = f"{name} figure, PNG + SVG, plain vs fast"
    _bench(benchmark, [name], path, inputs, tmp_path, benchmark.group)


@pytest.mark.parametrize("path", ["plain", "fast"])
def test_three_figures(benchmark, inputs, tmp_path, path):
    benchmark.group = "tracking + lambda sweep + capability, PNG + SVG, plain vs fast"
    _bench(benchmark, ["tracking", "lambda_sweep", "capability"], path, inputs, tmp_path, benchmark.group)
