# The reference study as its software ran: 24 participants, four (R, W) rings,
# gamma 0 / 0.4 / 0.8, linear blend, cosine reference 0.8 s (R = 0.06 m) and 1.3 s (R = 0.12 m),
# the blended command must enter the target, x3 stick scaling, 500 Hz control, 40 Hz logs.
name: pan2025
description: Replica of the AutonomyFitts teleoperation study (FR3, ring of 9 targets).
seed: 2025
robot:
  model: fr3
ring:
  origin_m: [0.5059, 0.0, 0.4346]
  plane: yz
task:
  n_targets: 9
  step: 5
  rings:
    - {radius_m: 0.06, width_m: 0.02, reference_duration_s: 0.8}
    - {radius_m: 0.06, width_m: 0.01, reference_duration_s: 0.8}
    - {radius_m: 0.12, width_m: 0.02, reference_duration_s: 1.3}
    - {radius_m: 0.12, width_m: 0.01, reference_duration_s: 1.3}
  reach_rule: command
  trial_timeout_s: 60
  first_movement: exclude
autonomy:
  profile: cosine
  levels: [0.0, 0.4, 0.8]
arbiters:
  - name: linear_blend
human:
  # The speed-accuracy operator, fitted on every level (`fittsbench calibrate --assisted`) and
  # validated by the pre-registered cross-validation (`fittsbench validate --protocol`; see
  # docs/human_models.md). `min_jerk` and `intermittent` remain available.
  name: speed_accuracy
  population: speed_accuracy
  participants: 24
  input_scale: 3.0
rates:
  control_hz: 500
  log_hz: 40
counterbalance: latin_square
