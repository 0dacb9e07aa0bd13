"""The paper's experiments as data, their runner and the reproduction report."""
from .scenario import Scenario, ScenarioResult, run, build_loop, reference_torque, scenario_metrics
from .paper import (FIGURES, TABLE_CONTROLLERS, CONDITIONS, CLAIM_RULES, comparison_scenarios, lambda_scenarios,
                    lyapunov_scenario, actuator_scenarios, run_table, table_csv, claim_verdicts,
                    convergence_evidence, LAMBDAS, LAMBDA_CONTROLLERS)
from .reproduce import reproduce, lyapunov_evidence

__all__ = ["Scenario", "ScenarioResult", "run", "build_loop", "reference_torque", "scenario_metrics", "FIGURES",
           "TABLE_CONTROLLERS", "CONDITIONS", "CLAIM_RULES", "comparison_scenarios", "lambda_scenarios",
           "lyapunov_scenario", "actuator_scenarios", "run_table", "table_csv", "claim_verdicts", "reproduce",
           "lyapunov_evidence", "convergence_evidence", "LAMBDAS", "LAMBDA_CONTROLLERS"]
