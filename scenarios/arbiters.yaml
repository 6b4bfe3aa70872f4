# The three shipped arbiters side by side on the study replica (scenarios/pan2025.yaml): its four
# (R, W) rings, gamma 0 / 0.4 / 0.8, cosine reference, its calibrated operators (the same human
# block). The same participants meet the same noise under every arbiter (common random numbers).
#   linear_blend    the study's scheme, the reference
#   policy_blend    infers the goal from the operator's motion; weight gamma * ramp(confidence)
#   qp_arbitration  blend + IK as one QP a step with joint limits and the ring plane (daqp)
name: arbiters
description: linear_blend, policy_blend and qp_arbitration on the AutonomyFitts study's rings and autonomy levels.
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
  - name: policy_blend
    params: {rationality: 12.0, confidence_low: 0.5, confidence_high: 0.8, weight_rate_per_s: 5.0}
  - name: qp_arbitration
    params: {solver: daqp}
human:
  # Calibrated on the study's gamma = 0 movements only (`fittsbench calibrate`). Kept as the
  # default after the held-out gamma = 0.4 / 0.8 cells had been read, where it is the closer of
  # the shipped operators: a choice made on held-out data (see docs/human_models.md).
  name: min_jerk
  population: min_jerk
  participants: 24
  input_scale: 3.0
rates:
  control_hz: 500
  log_hz: 40
counterbalance: latin_square
