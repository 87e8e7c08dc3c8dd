# Case 1c: ABFTSMC (not saturation-aware) with the 3e5 N m limit applied by the plant.
name: case1c
description: ABFTSMC, |u_i| <= 3e5 N m clipped at the plant, inertia error +20 %
duration_s: 20.0
control_rate_hz: 100.0
mode: lockstep
guidance: reference
controller: abftsmc
plant:
  torque_limit_mode: symmetric
  inertia_error_scale: 0.2
  disturbance_model: reference_sinusoid
controller_gains: {}
