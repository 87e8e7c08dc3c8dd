# Case 2 on the long guidance profile: CABFTSMC with the 3e5 N m limit at the plant,
# inertia error +20 %, reference disturbance, 60 s with three bank reversals
# (10-14 s, 25-29 s, 45-49 s) and two angle-of-attack changes (12-16 s, 40-44 s).
name: case2_long
description: CABFTSMC, |u_i| <= 3e5 N m, inertia error +20 %, long profile with bank reversals
duration_s: 60.0
control_rate_hz: 100.0
mode: lockstep
guidance: long_reversals
controller: cabftsmc
plant:
  torque_limit_mode: symmetric
  inertia_error_scale: 0.2
  disturbance_model: reference_sinusoid
controller_gains: {}
