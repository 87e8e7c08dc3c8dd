"""The plant's parameter table and the translation of its values into ``PlantModel``.

No rclpy (``ParameterSpec`` / ``ConfigurationError`` come from ``rlv_common.params``, the
role names from ``rlv_common.protocol``). The rows of the sensors, the actuator, the
saturation and the message drops are their stages' (``rlv_plant.non_ideal``, docs/design.md
§5 "Non-idealities"); vehicle defaults come from ``rlv_common.reference_vehicle``
(docs/design.md, section 5 "Reference scenario").
"""

from __future__ import annotations

import math

import numpy as np

from rlv_common import protocol
from rlv_common.params import EXECUTOR, ConfigurationError, ParameterSpec
from rlv_common.reference_vehicle import (
    CONTROL_RATE_HZ,
    DURATION_S,
    MASS_KG,
    MAX_CONTROL_RATE_HZ,
    MAX_DURATION_S,
    NOMINAL_INERTIA_KGM2,
    REFERENCE_AREA_M2,
    REFERENCE_CHORD_M,
    REFERENCE_SPAN_M,
)
from rlv_plant import non_ideal
from rlv_plant.aerodynamics import (
    DEFAULT_TABLE_DIRECTORY,
    ScaledAerodynamics,
    load_default_aerodynamics,
)
from rlv_plant.atmosphere import MAX_ALTITUDE_M as ATMOSPHERE_TOP_M
from rlv_plant.atmosphere import atmosphere
from rlv_plant.injections import (
    DISTURBANCE_MODELS,
    Disturbance,
    make_disturbance,
    true_inertia,
)
from rlv_plant.kernel import KERNELS
from rlv_plant.plant_model import InvalidStateError, PlantConfig, PlantModel
from rlv_plant.six_dof import VehicleProperties

PARAMETERS = (
    ParameterSpec('mode', 'lockstep', 'lockstep: step when the torque arrives; realtime: '
                  'pace steps to the wall clock', choices=protocol.MODES),
    ParameterSpec('control_rate_hz', CONTROL_RATE_HZ, 'control (step) rate in Hz', minimum=1.0,
                  maximum=MAX_CONTROL_RATE_HZ),
    ParameterSpec('duration_s', DURATION_S, 'simulated duration in s', minimum=0.0,
                  maximum=MAX_DURATION_S),
    ParameterSpec('integration_substeps', 1, 'RK4 sub-steps per control period (1 meets the '
                  'error budget, docs/performance.md)', minimum=1, maximum=10000),
    ParameterSpec('realtime_factor', 1.0, 'realtime mode: simulated s per wall s',
                  minimum=0.01, maximum=100.0),
    ParameterSpec('nominal_inertia_kgm2', list(NOMINAL_INERTIA_KGM2),
                  'nominal inertia J0, row-major 3x3, kg m^2', length=9),
    ParameterSpec('inertia_error_scale', 0.2, 'true inertia J = J0 (1 + scale) + matrix',
                  minimum=-0.9, maximum=10.0),
    ParameterSpec('inertia_error_matrix_kgm2', [0.0] * 9,
                  'additional inertia error dJ, row-major 3x3, kg m^2', length=9),
    ParameterSpec('inertia_perturbation', [0.0] * 6, 'full inertia perturbation: elements '
                  '[p11, p22, p33, p12, p13, p23] of a symmetric P; J becomes E J E with '
                  'E = expm(P/2), so J stays symmetric positive definite (dimensionless)',
                  minimum=-1.0, maximum=1.0, length=6),
    ParameterSpec('disturbance_model', 'reference_sinusoid', 'external disturbance torque model',
                  choices=DISTURBANCE_MODELS),
    ParameterSpec('disturbance_amplitude_Nm', 1.0e4, 'reference sinusoid amplitude A, N m',
                  minimum=0.0, maximum=1.0e9),
    ParameterSpec('disturbance_phase_deg', 0.0, 'reference sinusoid phase phi added to both '
                  'sines, deg', minimum=-360.0, maximum=360.0),
    ParameterSpec('disturbance_constant_Nm', [0.0] * 3, 'constant / step disturbance, N m',
                  minimum=-1.0e9, maximum=1.0e9, length=3),
    ParameterSpec('disturbance_step_time_s', 0.0, 'step disturbance onset time, s',
                  minimum=0.0, maximum=MAX_DURATION_S),
    ParameterSpec('disturbance_random_std_Nm', 1.0e4, 'band-limited random disturbance: '
                  'standard deviation per axis, N m', minimum=0.0, maximum=1.0e9),
    ParameterSpec('disturbance_random_bandwidth_hz', 1.0, 'band-limited random disturbance: '
                  'first-order corner frequency, Hz', minimum=1.0e-3, maximum=400.0),
    ParameterSpec('disturbance_random_seed', 0, 'band-limited random disturbance: seed '
                  '(same seed, same history)', minimum=0, maximum=2**31 - 1),
    ParameterSpec('initial_attitude_deg', [2.0, 1.0, 5.0], 'initial alpha, beta, sigma, deg',
                  minimum=-89.0, maximum=89.0, length=3),
    ParameterSpec('initial_body_rate_degps', [0.0] * 3, 'initial p, q, r, deg/s',
                  minimum=-1000.0, maximum=1000.0, length=3),
    ParameterSpec('initial_altitude_m', 40_000.0, 'initial geometric altitude, m', minimum=0.0,
                  maximum=120_000.0),
    ParameterSpec('initial_latitude_deg', 0.0, 'initial latitude, deg', minimum=-89.0,
                  maximum=89.0),
    ParameterSpec('initial_longitude_deg', 0.0, 'initial longitude, deg', minimum=-180.0,
                  maximum=180.0),
    ParameterSpec('initial_speed_mps', 3000.0, 'initial Earth-relative speed V, m/s',
                  minimum=10.0, maximum=12_000.0),
    ParameterSpec('initial_flight_path_deg', -1.0, 'initial flight-path angle gamma, deg '
                  '(positive climbing)', minimum=-80.0, maximum=80.0),
    ParameterSpec('initial_heading_deg', 45.0, 'initial heading chi from north, positive '
                  'towards east, deg', minimum=-360.0, maximum=360.0),
    ParameterSpec('vehicle_mass_kg', MASS_KG, 'vehicle mass, kg', minimum=1.0, maximum=1.0e7),
    ParameterSpec('reference_area_m2', REFERENCE_AREA_M2, 'aerodynamic reference area S, m^2',
                  minimum=0.01, maximum=1.0e4),
    ParameterSpec('reference_span_m', REFERENCE_SPAN_M, 'reference span for the optional roll/yaw '
                  'aerodynamic moments, m', minimum=0.01, maximum=1.0e3),
    ParameterSpec('reference_chord_m', REFERENCE_CHORD_M, 'reference chord for the optional pitch '
                  'aerodynamic moment, m', minimum=0.01, maximum=1.0e3),
    ParameterSpec('translational_dynamics', True, 'integrate the trajectory (false: attitude '
                  'only, the control-oriented model)'),
    ParameterSpec('earth_rotation', True, 'include Coriolis and centripetal terms of the Earth '
                  'rotation'),
    ParameterSpec('aerodynamic_forces', True, 'lift, drag and side force act on the trajectory'),
    ParameterSpec('aerodynamic_moments', False, 'add aerodynamic moments to the control torque '
                  '(off: the control input is the total torque, as in the paper)'),
    ParameterSpec('aero_lift_scale', 1.0, 'factor on the lift coefficient CL', minimum=0.1,
                  maximum=10.0),
    ParameterSpec('aero_drag_scale', 1.0, 'factor on the drag coefficient CD', minimum=0.1,
                  maximum=10.0),
    ParameterSpec('aero_side_force_scale', 1.0, 'factor on the side-force coefficient CY',
                  minimum=0.1, maximum=10.0),
    ParameterSpec('aero_table_dir', '', 'directory of CL/CD/CY tables (empty: the shipped '
                  'default tables in share/rlv_plant/aero)'),
    ParameterSpec('lockstep_peers', list(protocol.REQUIRED_BY_DEFAULT[1:]),
                  'roles that must be ready before step 0 (guidance, controller; add recorder '
                  'to require one); a recorder ready before step 0 joins the window anyway'),
    ParameterSpec('startup_timeout_s', 30.0, 'wall time to wait for peers before failing',
                  minimum=0.1, maximum=3600.0),
    ParameterSpec('peer_timeout_s', 10.0, 'wall time without the awaited message before the '
                  'peer is lost (a process the runner sees end is acted on at once)',
                  minimum=0.05, maximum=3600.0),
    ParameterSpec('peer_loss_policy', 'abort', 'what a lost peer (no answer within '
                  'peer_timeout_s) does to the run: abort it, or keep flying holding the last '
                  'torque (hold) or with zero torque (zero_torque), counting the steps',
                  choices=('abort', 'hold', 'zero_torque')),
    ParameterSpec('recorder_window_steps', 100, 'lockstep: how many steps the plant may run '
                  'ahead of the recorder acknowledgement', minimum=1,
                  maximum=protocol.CONTROL_LOOP_DEPTH // 2),
    ParameterSpec('max_abs_torque_Nm', 1.0e9, 'torque commands above this magnitude are '
                  'rejected as absurd, N m', minimum=1.0, maximum=1.0e15),
    ParameterSpec('auxiliary_every_steps', 1, 'publish geodetic, flight path and air data '
                  'every N steps (1: every step)', minimum=1, maximum=1_000_000),
    ParameterSpec('kernel', 'python', 'numerics of the plant step: python, or compiled (numba, '
                  'the same states; its import and cache load cost more than it saves on a '
                  '20 s run, docs/performance.md)', choices=KERNELS),
    EXECUTOR,
    ParameterSpec('progress_period_s', 1.0, 'simulated time between progress log lines, s',
                  minimum=0.0, maximum=1.0e5),
)


# Sensors, actuator, saturation, message drops: the rows the non-ideal stages own.
PARAMETERS = PARAMETERS + non_ideal.PARAMETERS


def disturbance_of(values: dict) -> Disturbance:
    """The disturbance torque model the plant's ``disturbance_*`` values describe."""
    return make_disturbance(values['disturbance_model'], values['disturbance_amplitude_Nm'],
                            values['disturbance_constant_Nm'],
                            values['disturbance_step_time_s'],
                            values['disturbance_random_std_Nm'],
                            values['disturbance_random_bandwidth_hz'],
                            values['disturbance_random_seed'],
                            math.radians(values['disturbance_phase_deg']))


def build_plant_model(values: dict, on_out_of_range=None) -> PlantModel:
    """Translate validated parameters into the pure plant model."""
    nominal = np.array(values['nominal_inertia_kgm2']).reshape(3, 3)
    inertia = true_inertia(nominal, values['inertia_error_scale'],
                           np.array(values['inertia_error_matrix_kgm2']).reshape(3, 3),
                           values['inertia_perturbation'])
    disturbance = disturbance_of(values)
    atmosphere_model, aerodynamics = environment_models(values, on_out_of_range)
    config = PlantConfig(
        inertia_kgm2=inertia,
        initial_attitude_rad=np.radians(values['initial_attitude_deg']),
        initial_body_rate_radps=np.radians(values['initial_body_rate_degps']),
        disturbance=disturbance,
        integration_substeps=values['integration_substeps'],
        initial_altitude_m=values['initial_altitude_m'],
        initial_latitude_rad=math.radians(values['initial_latitude_deg']),
        initial_longitude_rad=math.radians(values['initial_longitude_deg']),
        initial_speed_mps=values['initial_speed_mps'],
        initial_flight_path_rad=math.radians(values['initial_flight_path_deg']),
        initial_heading_rad=math.radians(values['initial_heading_deg']),
        vehicle=VehicleProperties(values['vehicle_mass_kg'], values['reference_area_m2'],
                                  values['reference_span_m'], values['reference_chord_m']),
        translational=values['translational_dynamics'],
        earth_rotation=values['earth_rotation'],
        aerodynamic_forces=values['aerodynamic_forces'],
        aerodynamic_moments=values['aerodynamic_moments'],
        atmosphere=atmosphere_model, aerodynamics=aerodynamics,
        atmosphere_top_m=ATMOSPHERE_TOP_M, kernel=values['kernel'],
        non_ideal=non_ideal.build(values, 1.0 / values['control_rate_hz']))
    return PlantModel(config)


def node_plant_model(values: dict, on_out_of_range=None) -> PlantModel:
    """``build_plant_model`` for the plant node's parameters as read: ConfigurationError
    (one line, naming what is wrong) for peers that are no role, an initial state outside
    the model's domain or values the model cannot take."""
    unknown_peers = set(values['lockstep_peers']) - set(protocol.ALL_ROLES)
    if unknown_peers:
        raise ConfigurationError(f"parameter 'lockstep_peers': unknown role(s) "
                                 f"{sorted(unknown_peers)}")
    try:
        return build_plant_model(values, on_out_of_range)
    except InvalidStateError as error:
        raise ConfigurationError(f'initial state: {error}') from None
    except ValueError as error:
        raise ConfigurationError(str(error)) from None


def ready_line(values: dict, steps: int, model: PlantModel) -> str:
    """How the plant node announces the run it is ready to fly (its start-up log)."""
    return (f'plant ready to start: mode={values["mode"]}, rate={values["control_rate_hz"]} '
            f'Hz, duration={values["duration_s"]} s ({steps} steps), non-ideal stages='
            f'{", ".join(model.non_ideal.names) or "none"}, '
            f'disturbance={values["disturbance_model"]}, peers={list(values["lockstep_peers"])}')


def environment_models(values: dict, on_out_of_range=None):
    """The atmosphere and the aerodynamic tables the plant flies through."""
    directory = values['aero_table_dir'] or DEFAULT_TABLE_DIRECTORY
    try:
        aerodynamics = load_default_aerodynamics(directory, on_out_of_range)
    except (OSError, ValueError) as error:
        raise ConfigurationError(f"parameter 'aero_table_dir': {error}") from None
    scales = (values['aero_lift_scale'], values['aero_drag_scale'],
              values['aero_side_force_scale'])
    if scales != (1.0, 1.0, 1.0):
        aerodynamics = ScaledAerodynamics(aerodynamics, *scales)
    return atmosphere, aerodynamics
