"""Tuning benchmark (pytest-benchmark): one preset, candidates x 8 training scenarios x 8 s at 1 kHz.

    PYTHONPATH=. python -m pytest benchmarks/bench_tune.py --benchmark-only -q \
        --benchmark-group-by=group --benchmark-columns=min,rounds

The issue's target is budget 1000 (1000 candidates x 8 scenarios x 8000 steps = 64 M plant steps) in
<= 120 s with numba on 2 cores. By default the budget is 120 (4 generations of 30: 7.7 M plant steps) and
the full budget is projected from the measured per-plant-step cost; set SPHERECTL_BENCH_FULL=1 to run
the full 1000. ``extra_info`` holds ``us_per_plant_step``, ``plant_steps`` and ``projected_budget_1000_s``.
numpy and numba run side by side (same process, same load): compare their ratio, not absolute times.
"""
import os

import pytest

from spherectl.motor import _numba_plant as nbp
from spherectl.tuning import population_plan, search_space, training_set, tune

pytestmark = pytest.mark.full  # budget-120 (or 1000) tuning runs
FULL = os.environ.get("SPHERECTL_BENCH_FULL") == "1"
TRAIN = training_set()  # 8 scenarios x 8 s at 1 kHz
STEPS = round(TRAIN.T / TRAIN.dt) + 1


@pytest.mark.benchmark(group="tune one preset (8 x 8 s scenarios per candidate)")
@pytest.mark.parametrize("be", ["numpy", "numba"])
@pytest.mark.parametrize("preset", ["smc-bl", "sta"])
def test_tune(benchmark, preset, be):
    budget = 1000 if (FULL and be == "numba") else 120
    m, g = population_plan(budget, len(search_space(preset)))
    n_cand = m * (g + 1)
    with nbp.backend(be):
        tune(preset, train=training_set(2, T=0.05, t_start=0.0), budget=10)  # warm-up / compile
        res = benchmark.pedantic(tune, args=(preset,), kwargs={"train": TRAIN, "budget": budget, "seed": 0},
                                 rounds=1, iterations=1)
    steps = n_cand * len(TRAIN) * STEPS
    per = benchmark.stats.stats.min / steps
    benchmark.extra_info.update({"budget": budget, "candidates": res.n_evaluations, "plant_steps": steps,
                                 "us_per_plant_step": per * 1e6,
                                 "projected_budget_1000_s": per * 1000 * len(TRAIN) * STEPS})
