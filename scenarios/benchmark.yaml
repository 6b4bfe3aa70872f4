# The standard comparison of the shipped arbiters (ours and two from the literature), on a task
# where they can differ: the study's four
# (R, W) rings plus two for a wider ID range (2.0 to 5.2 bits), gamma 0 / 0.4 / 0.8, and the open
# questions of the study's discussion switched on together:
#   - the robot does not know the goal: it infers it from the operator's command (policy_blend's
#     inference, computed once by the trial, so every arbiter meets the same robot);
#   - its autonomy errs: in a fifth of the movements it first heads for a wrong target for 0.3 s, and
#     its command carries 2 mm of smooth noise;
#   - teleoperation delays of 25 ms on the operator's view and on the command path;
#   - joint speed limits at half the FR3's, enforced on every arbiter's joint targets (they bind in
#     the fastest operators' movements and when the inferred goal switches; qp_arbitration plans
#     within them). Tighter limits or longer delays make the fastest synthetic operators
#     oscillate (their learnt display gain goes wrong), and their trials time out.
# The same participants meet the same noise and the same autonomy errors under every arbiter
# (common random numbers). The run's report compares the arbiters on that pairing (the paired
# design: per-participant differences, t over participants), failed trials counted, tested and
# penalised; the README gives its verdicts at seeds 2026-2030.
name: benchmark
description: Shipped arbiters, ours and the literature's, where they can differ (inferred goal, erring autonomy, 25 ms delays, binding joint speed limits), 6 rings of 2.0-5.2 bits x gamma 0 / 0.4 / 0.8.
seed: 2026
task:
  n_targets: 9
  step: 5
  rings:
    - {radius_m: 0.03, width_m: 0.02, reference_duration_s: 0.55}
    - {radius_m: 0.06, width_m: 0.02, reference_duration_s: 0.8}
    - {radius_m: 0.06, width_m: 0.01, reference_duration_s: 0.8}
    - {radius_m: 0.12, width_m: 0.02, reference_duration_s: 1.3}
    - {radius_m: 0.12, width_m: 0.01, reference_duration_s: 1.3}
    - {radius_m: 0.14, width_m: 0.008, reference_duration_s: 1.5}
  reach_rule: command
  trial_timeout_s: 60
  first_movement: exclude
autonomy:
  profile: cosine
  levels: [0.0, 0.4, 0.8]
  goal: inferred
  errors: {wrong_goal_probability: 0.2, wrong_goal_duration_s: 0.3, noise_m: 0.002}
teleoperation: {view_delay_s: 0.025, command_delay_s: 0.025}
limits: {joint_speed_scale: 0.5}
arbiters:
  - name: linear_blend
  - name: policy_blend
  - name: qp_arbitration
    params: {shortcut: true}
  # The literature's (docs/arbiters.md): Dragan & Srinivasa's confidence-based arbitration (its
  # aggressive preset) and Javdani et al.'s shared autonomy by hindsight optimisation.
  - name: dynamic_arbitration
  - name: hindsight_optimization
human:
  # The study replica's operator, cross-validated on the study (docs/human_models.md): it trades
  # its own accuracy for speed where the display moves less than its hand, as people do, so an
  # arbiter cannot score by leaning on the robot. min_jerk and intermittent remain available.
  name: speed_accuracy
  population: speed_accuracy
  participants: 24
  input_scale: 3.0
counterbalance: latin_square
