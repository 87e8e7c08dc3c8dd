# Case 2, the reference scenario and the default of scripts/sil.sh: CABFTSMC with the
# 3e5 N m torque limit at the plant, 20 % inertia error, the reference disturbance.
# Every value of it is a default of the parameter tables (rlv_sil/scenario.py for the
# scenario's keys, rlv_plant/plant_parameters.py, the law's PARAMETERS), so this file only
# names it. Copy it and add what differs: any scenario key, plant: {...} and
# controller_gains: {...} (scripts/sil.sh --help; README, "Parameters").
name: case2
description: CABFTSMC, |u_i| <= 3e5 N m, inertia error +20 %, reference disturbance
