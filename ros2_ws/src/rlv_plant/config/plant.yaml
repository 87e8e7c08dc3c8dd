# Plant defaults: the reference scenario of docs/design.md, section 5 "Reference scenario".
# Use with: --ros-args --params-file plant.yaml
# The vehicle (nominal inertia J0, mass, reference area / span / chord, torque limits) is not
# repeated here: the node's defaults read it from rlv_common/reference_vehicle.py. Set
# nominal_inertia_kgm2, vehicle_mass_kg, reference_area_m2, torque_limit_Nm, ... to override.
plant:
  ros__parameters:
    mode: lockstep                  # lockstep | realtime
    control_rate_hz: 100.0          # one step per control period
    duration_s: 20.0
    integration_substeps: 1         # RK4 sub-steps per period: 1 meets the error budget (docs/performance.md)
    realtime_factor: 1.0            # realtime mode only
    inertia_error_scale: 0.2        # true J = 1.2 J0
    inertia_error_matrix_kgm2: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    inertia_perturbation: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # P: J -> expm(P/2) J expm(P/2)
    torque_limit_mode: symmetric    # none | symmetric | asymmetric
    torque_rate_limit_Nmps: 0.0     # actuator slew-rate limit, 0: none
    disturbance_model: reference_sinusoid   # none | reference_sinusoid | constant | step | band_limited_random
    disturbance_amplitude_Nm: 1.0e4
    disturbance_phase_deg: 0.0      # phase of both reference sines
    disturbance_constant_Nm: [0.0, 0.0, 0.0]
    disturbance_step_time_s: 0.0
    disturbance_random_std_Nm: 10000.0
    disturbance_random_bandwidth_hz: 1.0
    disturbance_random_seed: 0
    initial_attitude_deg: [2.0, 1.0, 5.0]
    initial_body_rate_degps: [0.0, 0.0, 0.0]
    initial_altitude_m: 40000.0
    initial_latitude_deg: 0.0
    initial_longitude_deg: 0.0
    initial_speed_mps: 3000.0
    initial_flight_path_deg: -1.0     # gamma, positive climbing
    initial_heading_deg: 45.0         # chi from north, positive towards east
    translational_dynamics: true      # false: attitude only (control-oriented model)
    earth_rotation: true
    aerodynamic_forces: true
    aerodynamic_moments: false        # the paper's control input is the total torque
    aero_lift_scale: 1.0              # factors on CL, CD, CY (dispersions)
    aero_drag_scale: 1.0
    aero_side_force_scale: 1.0
    aero_table_dir: ''                # empty: shipped tables in share/rlv_plant/aero
    lockstep_peers: [guidance, controller]   # add recorder to require one (sil.sh does)
    startup_timeout_s: 30.0
    peer_timeout_s: 10.0
    peer_loss_policy: abort           # abort | hold | zero_torque
    recorder_window_steps: 100
    max_abs_torque_Nm: 1.0e9
    auxiliary_every_steps: 1        # geodetic / flight path / air data every N steps
    progress_period_s: 1.0
