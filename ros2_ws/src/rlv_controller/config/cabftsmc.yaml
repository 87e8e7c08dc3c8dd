# CABFTSMC (default law; paper Case 2, saturation-aware) gain set, tuned on the reference scenario (docs/design.md, "Reference scenario"):
# J = 1.2 J0, d(t) = 1e4 (1 + sin(pi t/125) + sin(pi t/250)) N m, 10 ms control period.
# A documented example, not needed to run: these values are the defaults of
# CABFTSMC.PARAMETERS in rlv_controller/laws/cabftsmc.py (ranges and units there), which
# controller_node uses without a parameter file. Copy and edit to tune.
# torque_limit_Nm is left out: it defaults to rlv_common.reference_vehicle.TORQUE_LIMIT_NM
# and the scenarios set it from the plant's limit.
controller:
  ros__parameters:
    controller: cabftsmc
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
    rate_command_limit_enabled: true  # OUR addition: limit the corrective part of omega_c to rate_command_limit_radps
    rate_command_limit_radps: [0.12, 0.12, 0.12]  # magnitude limit of the corrective part of omega_c per body axis (rad/s)
    conditional_integration: true  # OUR addition: freeze integrators and adaptive laws while the command exceeds torque_limit_Nm
    lambda21: [15.0, 15.0, 15.0]  # linear gain on the rate error e2 per axis (1/s)
    lambda22: [2.0, 2.0, 2.0]  # terminal gain on e2 ((rad/s)^(1-q2/p2)/s)
    q2: 5  # numerator of the rate terminal exponent q2/p2 (odd)
    p2: 7  # denominator of the rate terminal exponent q2/p2 (odd)
    k3: [0.02, 0.02, 0.02]  # fixed switching gain of the boundary-layer term, J0-normalised (rad/s^2)
    epsilon: 0.005  # boundary-layer width on |e2| (rad/s)
    gamma3: 0.5  # adaptation rate of rho3_hat (1/s)
    rho3_initial: 0.0  # initial rho3_hat (rad/s^2)
    delta3: 0.002  # dead zone of the rho3_hat law on |e2| (rad/s)
    gamma4: 1.0  # adaptation rate of beta_hat = 1/theta_min estimate (s/rad)
    inv_theta_initial: 1.0  # initial beta_hat (-)
    delta4: 0.01  # dead zone of the beta_hat law on |e2| (rad/s)
    inv_theta_bound_enabled: false  # OUR addition: keep beta_hat <= inv_theta_max
    inv_theta_max: 2.0  # upper bound of beta_hat (-)
    inv_theta_leakage_per_s: 1.0  # rate sigma4 at which beta_hat returns to 1 while nothing saturates (1/s)
