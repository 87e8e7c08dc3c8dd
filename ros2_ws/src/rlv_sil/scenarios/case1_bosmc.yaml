# Case 1, BOSMC baseline: same plant as case1, backstepping ordinary sliding mode.
name: case1_bosmc
description: BOSMC, no torque limit, inertia error +20 %, reference disturbance
controller: bosmc
plant:
  torque_limit_mode: none
