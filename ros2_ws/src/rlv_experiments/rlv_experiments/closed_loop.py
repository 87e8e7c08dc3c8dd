"""The closed loop law + plant model in one Python loop (no ROS, no recording).

Exactly what the plant node and the controller node do per lockstep step
(docs/design.md §4): the law sees attitude, rate and command of t_k, then
applied = plant.applied_torque(u_cmd, dt) and plant.advance(t_k, dt, applied).
Used by the law tests and the law study (:mod:`rlv_experiments.law_study`), where many
variants of a law must run in seconds; the recorded runs go through the runner.
"""

from __future__ import annotations

import numpy as np

from rlv_common.params import defaults
from rlv_common.reference_vehicle import nominal_inertia_matrix
from rlv_controller.laws import make_law
from rlv_guidance.command_profile import GuidanceProfile, reference_profile
from rlv_plant.injections import (
    NoDisturbance,
    ReferenceSinusoidDisturbance,
    TorqueLimit,
    true_inertia,
)
from rlv_plant.plant_model import InvalidStateError, PlantConfig, PlantModel
from rlv_plant.plant_parameters import PARAMETERS

# The reference scenario's plant (docs/design.md §5): the plant table's defaults.
REFERENCE_PLANT = defaults(PARAMETERS)


def simulate(law_name: str, limit_Nm: float | None = None, period_s: float = 0.01,
             duration_s: float = 20.0, nominal: bool = False, params: dict | None = None,
             profile: GuidanceProfile | None = None, translational: bool | None = None) -> dict:
    """Run ``law_name`` (gains ``params`` over its defaults) on the reference scenario.

    ``limit_Nm``: symmetric plant torque limit (None: unlimited); the law's
    ``torque_limit_Nm`` is not set here (pass it in ``params``). ``nominal``: the
    controller's own model - J = J0, no disturbance, no trajectory coupling.
    ``translational`` overrides the coupling alone (off is about 3x faster).
    Returns time histories; stops early at an invalid plant state (``completed`` False).
    """
    J0 = nominal_inertia_matrix()
    profile = profile or reference_profile()
    config = PlantConfig(
        inertia_kgm2=J0 if nominal else true_inertia(J0, REFERENCE_PLANT['inertia_error_scale']),
        initial_attitude_rad=np.radians(REFERENCE_PLANT['initial_attitude_deg']),
        torque_limit=TorqueLimit.symmetric(limit_Nm),
        disturbance=NoDisturbance() if nominal else ReferenceSinusoidDisturbance(),
        integration_substeps=max(1, int(round(period_s / 1e-3))),
        translational=(not nominal) if translational is None else translational)
    plant = PlantModel(config)
    law = make_law(law_name, params or {}, J0, period_s)
    steps = int(round(duration_s / period_s))
    time_s = np.arange(steps) * period_s
    attitude, rate, command = np.zeros((steps, 3)), np.zeros((steps, 3)), np.zeros((steps, 3))
    torque, applied = np.zeros((steps, 3)), np.zeros((steps, 3))
    diagnostics: dict[str, np.ndarray] = {}
    valid = steps
    for k in range(steps):
        command[k] = profile.command_at(time_s[k])
        attitude[k], rate[k] = plant.attitude_rad, plant.body_rate_radps
        output = law.step(attitude[k].copy(), rate[k].copy(), command[k].copy())
        torque[k] = output.torque_Nm
        for key, value in output.diagnostics.items():
            diagnostics.setdefault(key, np.zeros((steps, 3)))[k] = value
        applied[k] = plant.applied_torque(output.torque_Nm, period_s)
        try:
            plant.advance(time_s[k], period_s, applied[k])
        except InvalidStateError:
            valid = k + 1
            break
    cut = slice(0, valid)
    return {'t': time_s[cut], 'attitude': attitude[cut], 'rate': rate[cut],
            'command': command[cut], 'torque': torque[cut], 'applied': applied[cut],
            'diag': {key: value[cut] for key, value in diagnostics.items()},
            'completed': valid == steps, 'period_s': period_s, 'duration_s': duration_s}
