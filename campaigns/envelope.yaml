# The envelope of CABFTSMC (Case 2): 100 runs of the 20 s reference with the plant dispersed.
#   scripts/campaign.sh campaigns/envelope.yaml --out campaigns/envelope-run
# Format: docs/campaigns.md. A run passes on the tracking verdict of scripts/sil.sh.
name: envelope
description: CABFTSMC over inertia error, initial attitude and rates, disturbance amplitude and
  phase, aerodynamic coefficients +-10 % and torque limit 2.5e5..3.5e5 N m
base: case2
runs: 100
seed: 7
duration_s: 20
dispersions:
  plant.inertia_error_scale: {uniform: [-0.2, 0.4]}
  plant.inertia_perturbation: {uniform: [[-0.05, -0.05, -0.05, -0.02, -0.02, -0.02],
                                         [0.05, 0.05, 0.05, 0.02, 0.02, 0.02]]}
  plant.initial_attitude_deg: {normal: {mean: [2, 1, 5], std: [1, 0.5, 2]}}
  plant.initial_body_rate_degps: {truncated_normal: {mean: 0, std: 0.5, low: -2, high: 2}}
  plant.disturbance_amplitude_Nm: {uniform: [5.0e3, 2.0e4]}
  plant.disturbance_phase_deg: {uniform: [0, 360]}
  plant.aero_lift_scale: {uniform: [0.9, 1.1]}
  plant.aero_drag_scale: {uniform: [0.9, 1.1]}
  plant.aero_side_force_scale: {uniform: [0.9, 1.1]}
  plant.torque_limit_Nm: {uniform: [2.5e5, 3.5e5], shared: true}
criteria:
  max_error_after_deg: {after_s: 8, limit: 0.5, outside_maneuvers: false}
