"""The plant as a pure model: vehicle state, injections, non-idealities, fixed-step stepping.

The plant node only translates messages; everything that decides what the
controller is tested against lives here and in ``rlv_plant.non_ideal`` (the pipeline the
stepper applies around each step), testable without ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rlv_plant import kernel, six_dof
from rlv_plant.injections import Disturbance, NoDisturbance
from rlv_plant.integrators import rk4_integrate, rk4_sample_times
from rlv_plant.non_ideal import NonIdealities
from rlv_plant.six_dof import SixDofModel, VehicleProperties

# Beyond these the equations are singular or meaningless: the run is void.
MAX_ABS_SIDESLIP_RAD = math.radians(80.0)
MAX_ABS_FLIGHT_PATH_RAD = math.radians(85.0)


@dataclass
class PlantConfig:
    inertia_kgm2: np.ndarray                   # true inertia J = J0 + dJ
    initial_attitude_rad: np.ndarray           # alpha, beta, sigma
    initial_body_rate_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    disturbance: Disturbance = field(default_factory=NoDisturbance)
    integration_substeps: int = 1              # RK4 steps per control period
    # Translational initial state and model switches.
    initial_altitude_m: float = 40_000.0
    initial_longitude_rad: float = 0.0
    initial_latitude_rad: float = 0.0
    initial_speed_mps: float = 3000.0
    initial_flight_path_rad: float = math.radians(-1.0)
    initial_heading_rad: float = math.radians(45.0)
    vehicle: VehicleProperties = field(default_factory=VehicleProperties)
    translational: bool = True
    earth_rotation: bool = True
    aerodynamic_forces: bool = True
    aerodynamic_moments: bool = False
    atmosphere: object = None                  # callable altitude_m -> state
    aerodynamics: object = None                # coefficients(alpha, beta, mach)
    atmosphere_top_m: float = math.inf
    kernel: str = 'python'                     # one of kernel.KERNELS: numerics of a step
    # Sensors, actuator, saturation, message drops (rlv_plant.non_ideal); default: none.
    non_ideal: NonIdealities = field(default_factory=NonIdealities)


class InvalidStateError(RuntimeError):
    """The vehicle left the domain where the model means anything."""


class PlantModel:
    """6-DOF plant: disturbance and inertia error in the dynamics, RK4 sub-stepped; its
    ``non_ideal`` pipeline is applied around each step by the stepper."""

    def __init__(self, config: PlantConfig):
        self.config = config
        aero_on = config.aerodynamic_forces and config.aerodynamics is not None
        self.dynamics = SixDofModel(
            config.inertia_kgm2, config.vehicle,
            atmosphere=config.atmosphere if (aero_on or config.aerodynamic_moments) else None,
            aerodynamics=config.aerodynamics, translational=config.translational,
            earth_rotation=config.earth_rotation, aerodynamic_forces=config.aerodynamic_forces,
            aerodynamic_moments=config.aerodynamic_moments)
        self.atmosphere = config.atmosphere
        attitude = np.asarray(config.initial_attitude_rad, dtype=float)
        rate = np.asarray(config.initial_body_rate_radps, dtype=float)
        if attitude.shape != (3,) or rate.shape != (3,):
            raise ValueError('initial attitude and body rate need three values each')
        self.state = np.concatenate((
            [six_dof.EARTH_RADIUS_M + config.initial_altitude_m, config.initial_longitude_rad,
             config.initial_latitude_rad, config.initial_speed_mps,
             config.initial_flight_path_rad, config.initial_heading_rad],
            attitude, rate))
        self.non_ideal = config.non_ideal
        # Only where the aerodynamic forces fly: without them alpha reaches no data.
        self.aerodynamic_alpha_range_deg = (
            getattr(config.aerodynamics, 'alpha_range_deg', None) if aero_on else None)
        self.check_state()
        self.compiled = kernel.CompiledStep.for_model(self.dynamics, self.state, config.kernel)

    @property
    def attitude_rad(self) -> np.ndarray:
        return self.state[six_dof.ALPHA:six_dof.SIGMA + 1]

    @property
    def body_rate_radps(self) -> np.ndarray:
        return self.state[six_dof.P:six_dof.R + 1]

    @property
    def altitude_m(self) -> float:
        return float(self.state[six_dof.RADIUS] - six_dof.EARTH_RADIUS_M)

    @property
    def flight_path(self) -> np.ndarray:
        """[V (m/s), gamma (rad), chi (rad)]."""
        return self.state[six_dof.SPEED:six_dof.CHI + 1]

    def geodetic(self) -> tuple[float, float, float]:
        """(latitude deg, longitude deg, altitude m) on the spherical Earth."""
        return (math.degrees(self.state[six_dof.LATITUDE]),
                math.degrees(self.state[six_dof.LONGITUDE]), self.altitude_m)

    def air_data(self) -> six_dof.AirData:
        if self.atmosphere is None:
            return six_dof.AirData(0.0, 0.0, 0.0, self.altitude_m)
        saved = self.dynamics.atmosphere
        self.dynamics.atmosphere = self.atmosphere
        try:
            return self.dynamics.air_data(self.state)
        finally:
            self.dynamics.atmosphere = saved

    def disturbance_torque(self, time_s: float) -> np.ndarray:
        return self.config.disturbance.torque_Nm(time_s)

    def advance(self, time_s: float, period_s: float, applied_Nm: np.ndarray) -> None:
        """Integrate from ``time_s`` over ``period_s`` with the applied torque held.

        The period is split at the disturbance's breakpoints (the random one's
        sample grid, a step's time) so RK4 never straddles a kink: an injected
        disturbance acts exactly whatever ``integration_substeps`` is.
        """
        disturbance = self.config.disturbance
        dynamics = self.dynamics

        def derivative(t: float, x: np.ndarray) -> np.ndarray:
            return dynamics.derivative(x, applied_Nm + disturbance.torque_Nm(t))

        state = self.state
        for start_s, duration_s, substeps in integration_segments(
                time_s, period_s, self.config.integration_substeps,
                disturbance.breakpoints_s(time_s, time_s + period_s)):
            try:
                compiled = self._integrate_compiled(state, start_s, duration_s, substeps,
                                                    applied_Nm)
                state = (rk4_integrate(derivative, start_s, state, duration_s, substeps)
                         if compiled is None else compiled)
            except (ValueError, ZeroDivisionError, OverflowError) as error:
                raise InvalidStateError(f'dynamics failed ({error})') from None
        self.state = state
        self.check_state()

    def _integrate_compiled(self, state, start_s, duration_s, substeps, applied_Nm):
        """The kernel's result, or None: then the pure-Python path takes the segment."""
        if self.compiled is None:
            return None
        disturbance = self.config.disturbance
        torque = applied_Nm + np.array([[disturbance.torque_Nm(t) for t in times]
                                        for times in rk4_sample_times(start_s, duration_s,
                                                                      substeps)])
        ok, result = self.compiled.integrate(state, torque, substeps, duration_s / substeps)
        return result if ok else None

    def check_state(self) -> None:
        state = self.state.tolist()     # Python floats: cheaper to test than numpy scalars
        if not all(map(math.isfinite, state)):
            raise InvalidStateError('state is not finite (NaN or inf)')
        if abs(state[six_dof.BETA]) >= MAX_ABS_SIDESLIP_RAD:
            raise InvalidStateError(
                f'sideslip {math.degrees(state[six_dof.BETA]):.1f} deg reached the '
                f'{math.degrees(MAX_ABS_SIDESLIP_RAD):.0f} deg validity limit')
        alpha_range = self.aerodynamic_alpha_range_deg
        if alpha_range is not None:
            alpha_deg = math.degrees(state[six_dof.ALPHA])
            if not alpha_range[0] <= alpha_deg <= alpha_range[1]:
                raise InvalidStateError(
                    f'angle of attack {alpha_deg:.1f} deg left the aerodynamic data\'s '
                    f'{alpha_range[0]:g}..{alpha_range[1]:g} deg validity limit')
        if self.config.translational:
            if self.altitude_m < 0.0:
                raise InvalidStateError(f'altitude {self.altitude_m:.0f} m is below 0')
            if self.altitude_m > self.config.atmosphere_top_m:
                raise InvalidStateError(f'altitude {self.altitude_m:.0f} m is above the '
                                        f'atmosphere model top '
                                        f'{self.config.atmosphere_top_m:.0f} m')
            if state[six_dof.SPEED] <= 1.0:
                raise InvalidStateError(f'speed {state[six_dof.SPEED]:.2f} m/s is not positive')
            if abs(state[six_dof.GAMMA]) >= MAX_ABS_FLIGHT_PATH_RAD:
                raise InvalidStateError(
                    f'flight-path angle {math.degrees(state[six_dof.GAMMA]):.1f} deg reached '
                    f'the {math.degrees(MAX_ABS_FLIGHT_PATH_RAD):.0f} deg validity limit')


def integration_segments(time_s: float, period_s: float, substeps: int, breakpoints_s):
    """(start, duration, RK4 steps) pieces of one period, cut at ``breakpoints_s``.

    Without breakpoints: the whole period in ``substeps`` steps. With them, each
    piece gets its share of the steps (at least one).
    """
    if not breakpoints_s:
        return [(time_s, period_s, substeps)]
    edges = [time_s, *breakpoints_s, time_s + period_s]
    return [(start, end - start, max(1, math.ceil(substeps * (end - start) / period_s - 1e-9)))
            for start, end in zip(edges, edges[1:])]
