"""The ``reproduce`` executable: the paper's reproduction (rlv_analysis.reproduction)
flown through this package's runner.

rlv_analysis reads runs and must not depend on the package that makes them, so
the runner is handed to it here.
"""

from __future__ import annotations

import sys

from rlv_analysis.reproduction import cli
from rlv_sil import scenario as scenarios
from rlv_sil.runner import run_scenario as run_graph


def run_scenario(base: str, run_dir: str, *, duration_s: float, plant: dict,
                 controller_gains: dict, law_torque_limit_Nm: float | None, log_path: str):
    """One reproduction run: ``base`` with overrides, through the four-process graph."""
    scenario = scenarios.apply_overrides(
        scenarios.load_scenario(base), duration_s=duration_s, plant=plant,
        controller_gains=controller_gains,
        law_torque_limit='plant' if law_torque_limit_Nm is None else law_torque_limit_Nm)
    with open(log_path, 'w', encoding='utf-8') as log:
        def write(line: str) -> None:
            log.write(line + '\n')
            log.flush()
        outcome = run_graph(scenario, run_dir, report=False, log=write,
                            on_start=lambda domain: write(f'ROS_DOMAIN_ID={domain}'))
        if outcome.failure:
            write(f'FAILED: {outcome.failure}')
    return outcome


def main(argv=None) -> int:
    return cli.main(sys.argv[1:] if argv is None else argv, run_scenario=run_scenario)


if __name__ == '__main__':
    sys.exit(main())
