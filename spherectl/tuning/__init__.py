"""Fair gain tuning: one tuner for every preset, training and held-out evaluation sets (EvalSet), comparison.

* :func:`tune` — differential evolution over documented per-preset bounds
  (:data:`PRESET_BOUNDS`), each generation x the training scenarios as one batch;
* :func:`training_set`, :func:`heldout_sets` — the evaluation sets (:class:`EvalSet`);
* :func:`family_training_sets`, :func:`family_heldout_sets` — the tuner's default training sets (four
  reference families over the envelope's plant box) and the held-out families it never sees;
* :class:`RobustObjective` — the default objective (mean + CVaR of RMS error + weighted torque total
  variation; a failure or a lost reference is infeasible); :class:`TrackingObjective` — the mean only;
* :func:`tune_presets` / ``spherectl tune`` — equal budget for every preset, a gains file with provenance;
* :func:`compare`, :func:`pareto_figure` — the report's comparison table and RMS-vs-TV Pareto figure.
"""
from .compare import compare, comparison_markdown, heldout_verdicts, pareto_figure
from .objective import DEFAULT_TV_WEIGHT, PENALTY, ITAEObjective, RobustObjective, TrackingObjective, lost_reference
from .families import (HELDOUT_FAMILIES, TRAINING_FAMILIES, check_disjoint, family_heldout_sets,
                       family_training_sets)
from .scenarios import (EvalSet, build_loop, evaluate, evaluate_pooled, evaluate_sets, heldout_sets, training_set,
                        training_sets)
from .space import PRESET_BOUNDS, Bound, search_space
from .tune import TuneResult, minimise, population_plan, tune, tune_presets, write_gains

__all__ = ["tune", "TuneResult", "minimise", "population_plan", "tune_presets", "write_gains",
           "EvalSet", "training_set", "training_sets", "heldout_sets", "evaluate", "evaluate_sets", "evaluate_pooled", "build_loop",
           "TrackingObjective", "ITAEObjective", "RobustObjective", "lost_reference", "DEFAULT_TV_WEIGHT", "PENALTY",
           "family_training_sets", "family_heldout_sets", "check_disjoint", "TRAINING_FAMILIES", "HELDOUT_FAMILIES",
           "PRESET_BOUNDS", "Bound", "search_space", "compare", "comparison_markdown", "heldout_verdicts", "pareto_figure"]


def __getattr__(name):
    from . import scenarios as _scenarios

    if name in _scenarios.DEPRECATED_NAMES:  # ScenarioSet: the deprecated name of EvalSet
        return getattr(_scenarios, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
