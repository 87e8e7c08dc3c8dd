# Case 2 on the long guidance profile: 60 s with three bank reversals (10-14 s, 25-29 s,
# 45-49 s) and two angle-of-attack changes (12-16 s, 40-44 s); otherwise case2.yaml.
name: case2_long
description: CABFTSMC, |u_i| <= 3e5 N m, inertia error +20 %, long profile with bank reversals
duration_s: 60.0
guidance: long_reversals
