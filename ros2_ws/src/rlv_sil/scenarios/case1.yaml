# Case 1: ABFTSMC without torque limit; otherwise the reference scenario (case2.yaml).
name: case1
description: ABFTSMC, no torque limit, inertia error +20 %, reference disturbance
controller: abftsmc
plant:
  torque_limit_mode: none
