"""The paper's experiments as data, their runner and the reproduction report."""
from .scenario import Case, CaseResult, run, build_loop, reference_torque, scenario_metrics
from .paper import (FIGURES, TABLE_CONTROLLERS, CONDITIONS, CLAIM_RULES, comparison_scenarios, lambda_scenarios,
                    lyapunov_scenario, lyapunov_scenarios, LYAPUNOV_OFFSETS, actuator_scenarios, run_table, table_csv, claim_verdicts,
                    convergence_evidence, lambda_limits, LAMBDAS, LAMBDA_CONTROLLERS)
from .reproduce import reproduce, lyapunov_evidence
from .lyapunov import surface_torque, fit_theta_star, lyapunov_terms, paper_lyapunov
from .scenario import initial_plant_state, torque_shares, run_batched, run_many
from . import realistic  # noqa: F401  (issue 21: the realistic condition)
from . import scenario as _scenario


def __getattr__(name):
    if name in _scenario.DEPRECATED_NAMES:  # Scenario, ScenarioResult: deprecated names of Case, CaseResult
        return getattr(_scenario, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["Case", "CaseResult", "run", "build_loop", "reference_torque", "scenario_metrics", "FIGURES",
           "TABLE_CONTROLLERS", "CONDITIONS", "CLAIM_RULES", "comparison_scenarios", "lambda_scenarios",
           "lyapunov_scenario", "lyapunov_scenarios", "LYAPUNOV_OFFSETS", "actuator_scenarios", "run_table", "table_csv", "claim_verdicts", "reproduce",
           "lyapunov_evidence", "convergence_evidence", "lambda_limits", "LAMBDAS", "LAMBDA_CONTROLLERS",
           "surface_torque", "fit_theta_star", "lyapunov_terms", "paper_lyapunov", "initial_plant_state", "torque_shares", "run_batched", "run_many"]
