# Case 2 (reference scenario, the default of scripts/sil.sh): CABFTSMC with the
# 3e5 N m torque limit at the plant, 20 % inertia error, reference disturbance.
name: case2
description: CABFTSMC, |u_i| <= 3e5 N m, inertia error +20 %, reference disturbance
duration_s: 20.0
control_rate_hz: 100.0
mode: lockstep
guidance: reference
controller: cabftsmc
plant:
  torque_limit_mode: symmetric
  inertia_error_scale: 0.2
  disturbance_model: reference_sinusoid
controller_gains: {}
