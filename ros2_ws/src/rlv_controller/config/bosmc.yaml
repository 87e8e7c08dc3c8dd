# BOSMC baseline (linear manifolds, sign switching: chatters by design) gain set, tuned on the reference scenario (docs/design.md, "Reference scenario"):
# J = 1.2 J0, d(t) = 1e4 (1 + sin(pi t/125) + sin(pi t/250)) N m, 10 ms control period.
# A documented example, not needed to run: these values are the defaults of
# BOSMC.PARAMETERS in rlv_controller/laws/bosmc.py (ranges and units there), which
# controller_node uses without a parameter file. Copy and edit to tune.
controller:
  ros__parameters:
    controller: bosmc
    c1: [1.0, 1.0, 1.0]  # linear attitude gain per channel (1/s)
    eta1: [0.01, 0.01, 0.01]  # attitude switching gain per channel (rad/s)
    c2: [15.0, 15.0, 15.0]  # linear rate gain per axis (1/s)
    eta2: [0.1, 0.1, 0.1]  # rate switching gain per axis, J0-normalised (rad/s^2)
    command_filter_natural_frequency_radps: 100.0  # natural frequency of the filter giving Omega_c' from the command (rad/s)
    command_filter_damping: 0.8  # damping ratio of the command filter (-)
    rate_filter_natural_frequency_radps: 50.0  # natural frequency of the second-order filter on omega_c (rad/s)
    rate_filter_damping: 0.8  # damping ratio of the filter on omega_c (-)
