# ABFTSMC (paper Case 1; ignores the actuator limit) gain set, tuned on the reference scenario (docs/design.md, "Reference scenario"):
# J = 1.2 J0, d(t) = 1e4 (1 + sin(pi t/125) + sin(pi t/250)) N m, 10 ms control period.
# A documented example, not needed to run: these values are the defaults of
# ABFTSMC.PARAMETERS in rlv_controller/laws/abftsmc.py (ranges and units there), which
# controller_node uses without a parameter file. Copy and edit to tune.
# torque_limit_Nm is left out: it defaults to rlv_common.reference_vehicle.TORQUE_LIMIT_NM
# and the scenarios set it from the plant's limit.
controller:
  ros__parameters:
    controller: abftsmc
    lambda11: [1.1, 0.5, 1.1]  # linear gain of the attitude manifold s1 per channel (1/s)
    lambda12: [0.55, 0.2, 0.55]  # terminal gain of the attitude manifold s1 (rad^(1-q1/p1)/s)
    q1: 5  # numerator of the attitude terminal exponent q1/p1 (odd)
    p1: 7  # denominator of the attitude terminal exponent q1/p1 (odd)
    k1: [0.005, 0.005, 0.005]  # fixed switching gain of omega_n per channel (rad/s^2)
    switching_boundary_s1: 0.002  # boundary layer phi1 of the omega_n switching term, sat(s1/phi1); 0 = sign (rad/s)
    gamma1: 0.05  # adaptation rate of rho1_hat (1/s^2)
    rho1_initial: 0.0  # initial rho1_hat (rad/s^2)
    delta1: 0.005  # dead zone of the rho1_hat law on |s1| (rad/s)
    command_filter_natural_frequency_radps: 100.0  # natural frequency of the filter giving Omega_c' from the command (rad/s)
    command_filter_damping: 0.8  # damping ratio of the command filter (-)
    rate_filter_natural_frequency_radps: 50.0  # natural frequency of the second-order filter on omega_c (rad/s)
    rate_filter_damping: 0.8  # damping ratio of the filter on omega_c (-)
    attitude_differentiator_lipschitz: 5.0  # Levant differentiator constant L for e1, bound on |e1''| (rad/s^2)
    attitude_differentiator_boundary: 0.001  # saturation width phi of the e1 differentiator (rad)
    internal_substep_s: 0.001  # longest internal Euler step of the Levant differentiators (s)
    rate_command_limit_enabled: false  # OUR addition: limit the corrective part of omega_c to rate_command_limit_radps
    rate_command_limit_radps: [0.12, 0.12, 0.12]  # magnitude limit of the corrective part of omega_c per body axis (rad/s)
    conditional_integration: false  # OUR addition: freeze integrators and adaptive laws while the command exceeds torque_limit_Nm
    lambda21: [15.0, 15.0, 15.0]  # linear gain of the rate manifold s2 per axis (1/s)
    lambda22: [2.0, 2.0, 2.0]  # terminal gain of the rate manifold s2 ((rad/s)^(1-q2/p2)/s)
    q2: 5  # numerator of the rate terminal exponent q2/p2 (odd)
    p2: 7  # denominator of the rate terminal exponent q2/p2 (odd)
    k2: [0.2, 0.2, 0.2]  # fixed switching gain of u_n per axis, J0-normalised (rad/s^3)
    switching_boundary_s2: 0.02  # boundary layer phi2 of the u_n switching term, sat(s2/phi2); 0 = sign (rad/s^2)
    gamma2: 1.0  # adaptation rate of rho2_hat (1/s^2)
    rho2_initial: 0.0  # initial rho2_hat (rad/s^3)
    delta2: 0.02  # dead zone of the rho2_hat law on |s2| (rad/s^2)
    rate_differentiator_lipschitz: 50.0  # Levant differentiator constant L for e2, bound on |e2''| (rad/s^3)
    rate_differentiator_boundary: 0.01  # saturation width phi of the e2 differentiator (rad/s)
