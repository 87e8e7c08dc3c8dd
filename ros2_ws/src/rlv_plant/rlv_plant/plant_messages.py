"""The plant's outputs of a step as the contract's messages (no rclpy use of its own).

One encoding for the plant node (which publishes them) and the direct engine (which
records them, ``rlv_sil.direct_engine``): docs/design.md §3 "Topic contract" and §4. The
state stamped t_k is /clock, the measured attitude and body rate, the truth beside them
when a sensor model is on and, every ``auxiliary_every_steps``, the trajectory (geodetic
fix, flight path, air data); the torques of step k (applied, disturbance, the loop-break
excitation in its window) follow it; the
run's status carries the stepper's values. A vector goes out as three Python floats, the
values a CDR message carries (``contract`` codecs).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from sensor_msgs.msg import NavSatFix, NavSatStatus

from rlv_common import contract
from rlv_plant.plant_model import PlantModel
from rlv_plant.stepper import format_value

TRAJECTORY_TOPICS = (contract.GEODETIC, contract.FLIGHT_PATH, contract.AIR_DATA)


def floats(vector) -> tuple[float, float, float]:
    """A 3-vector as the float64 values a message carries."""
    return tuple(vector.tolist() if type(vector) is np.ndarray else map(float, vector))


def state_vectors(model: PlantModel, measured: tuple[np.ndarray, np.ndarray]) -> tuple:
    """((topic, values), ...) of the state of this step: the ``measured`` attitude and body
    rate (the controller's input, first), then the truth when a sensor model is on."""
    attitude, body_rate = measured
    vectors = ((contract.ATTITUDE, floats(attitude)), (contract.BODY_RATE, floats(body_rate)))
    if model.non_ideal.measures:
        vectors += ((contract.TRUTH_ATTITUDE, floats(model.attitude_rad)),
                    (contract.TRUTH_BODY_RATE, floats(model.body_rate_radps)))
    return vectors


def trajectory_vectors(model: PlantModel) -> tuple:
    """((topic, values), ...) of the flight path and the air data (beside the geodetic fix)."""
    air = model.air_data()
    return ((contract.FLIGHT_PATH, floats(model.flight_path)),
            (contract.AIR_DATA, floats((air.mach, air.dynamic_pressure_Pa, air.density_kgpm3))))


def geodetic_fix(model: PlantModel, time_ns: int) -> NavSatFix:
    fix = NavSatFix()
    fix.header.stamp = contract.stamp_from_ns(time_ns)
    fix.header.frame_id = contract.BODY_FRAME_ID
    fix.status.status = NavSatStatus.STATUS_FIX
    fix.latitude, fix.longitude, fix.altitude = model.geodetic()
    fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return fix


def step_torque_vectors(model: PlantModel, applied_Nm: np.ndarray,
                        disturbance_Nm: np.ndarray) -> tuple:
    """((topic, values), ...) of the torques of the step just applied: the applied and the
    disturbance torque, and the loop-break excitation in its window."""
    vectors = ((contract.APPLIED_TORQUE, floats(applied_Nm)),
               (contract.DISTURBANCE_TORQUE, floats(disturbance_Nm)))
    excitation = model.non_ideal.excitation_Nm
    if excitation is not None:
        vectors += ((contract.EXCITATION_TORQUE, floats(excitation)),)
    return vectors


def encoded(vectors, time_ns: int) -> list[tuple[contract.Topic, bytes]]:
    """(topic, CDR bytes) of ``vectors`` stamped ``time_ns``, by their topics' codecs."""
    return [(topic, topic.codec.encode(time_ns, *values)) for topic, values in vectors]


def state_messages(model: PlantModel, time_ns: int, measured, trajectory: bool) -> list:
    """(topic, message) of the state stamped ``time_ns``, in publication order: CDR bytes,
    and the geodetic fix as a message object."""
    messages = [(contract.CLOCK, contract.CLOCK.codec.encode(time_ns)),
                *encoded(state_vectors(model, measured), time_ns)]
    if trajectory:
        messages.append((contract.GEODETIC, geodetic_fix(model, time_ns)))
        messages += encoded(trajectory_vectors(model), time_ns)
    return messages


def step_torque_messages(model: PlantModel, time_ns: int, applied_Nm: np.ndarray,
                         disturbance_Nm: np.ndarray) -> list[tuple[contract.Topic, bytes]]:
    """(topic, CDR bytes) of the torques of the step stamped ``time_ns``."""
    return encoded(step_torque_vectors(model, applied_Nm, disturbance_Nm), time_ns)


def status_message(level: int, message: str, values: dict,
                   hardware_id: str) -> DiagnosticStatus:
    """/rlv/plant/status: the run's state and the stepper's values (counters, times)."""
    return DiagnosticStatus(
        level=bytes([level]), name='rlv_plant', message=message, hardware_id=hardware_id,
        values=[KeyValue(key=key, value=format_value(value)) for key, value in values.items()])
