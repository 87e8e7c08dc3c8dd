# Where CABFTSMC (Case 2) breaks: 200 runs of the 20 s reference dispersed well past the
# envelope (campaigns/envelope.yaml), so that about half of them fail; the report locates the
# boundary (pass probability against each parameter) and the failing runs.
#   scripts/campaign.sh campaigns/edge.yaml --engine direct --out campaigns/edge-run
# Format: docs/campaigns.md.
name: edge
description: CABFTSMC (Case 2) well past the reference envelope, to find where it breaks
base: case2
runs: 200
seed: 3
duration_s: 20
dispersions:
  plant.torque_limit_Nm: {uniform: [1.0e5, 3.5e5], shared: true}
  plant.inertia_error_scale: {uniform: [-0.4, 1.2]}
  plant.disturbance_amplitude_Nm: {uniform: [5.0e3, 6.0e4]}
  plant.initial_body_rate_degps: {uniform: [-4, 4]}
criteria:
  max_error_after_deg: {after_s: 8, limit: 0.5, outside_maneuvers: false}
