# Population of the intermittent operator, calibrated by `fittsbench calibrate` on
# gamma = 0 movements only. Read by a scenario's `human.population`.
model: intermittent
calibration:
  method: 'method of moments: ring means and the spread of participant means, gamma = 0 only'
  command: fittsbench calibrate all_times --model intermittent --design 384 --iterations 4 --seed 0 --trials
    1 --first-movement exclude
  options:
    design: 384
    iterations: 4
    seed: 0
    trials: 1
    first_movement: exclude
  data: all_times
  data_sha256: 04619f6762aa9a559a79a16d052c60086a1cb9b8c239bec1fea09f3e900c7594
  source: 'the study''s all_times files: 7 movements per trial, the first movement already dropped by
    the study; gamma = 0 rows only (672 rows, 24 participants)'
  fittsbench_version: 0.1.0
  participants: 24
  rings:
  - R0.06-W0.01
  - R0.06-W0.02
  - R0.12-W0.01
  - R0.12-W0.02
  ring_means_real_s:
  - 1.63829
  - 1.21772
  - 2.15987
  - 1.70013
  ring_means_sim_s:
  - 1.64458
  - 1.22453
  - 2.14696
  - 1.70503
  spread_real_s: 0.21731
  spread_sim_s: 0.21578
parameters:
  primary_time_s:
    mean: 0.630935
    sd: 0.120837
    lower: 0.2
    upper: 2.5
  endpoint_cv:
    mean: 0.13
    sd: 0.0
    lower: 0.0
    upper: 0.6
  reaction_s:
    mean: 0.182
    sd: 0.0
    lower: 0.0
    upper: 1.0
  reaction_tail_s:
    mean: 0.101
    sd: 0.0
    lower: 0.0
    upper: 2.0
  interval_s:
    mean: 0.236
    sd: 0.0
    lower: 0.02
    upper: 2.0
  interval_sigma:
    mean: 0.026
    sd: 0.0
    lower: 0.0
    upper: 2.0
  interval_tail_s:
    mean: 0.063
    sd: 0.0
    lower: 0.0
    upper: 2.0
  overlap_from:
    mean: 0.899
    sd: 0.0
    lower: 0.0
    upper: 1.0
  undershoot:
    mean: 0.35
    sd: 0.0
    lower: 0.0
    upper: 0.9
  across_ratio:
    mean: 0.74
    sd: 0.0
    lower: 0.0
    upper: 5.0
  noise_floor_m:
    mean: 0.0102044
    sd: 0.0
    lower: 0.0
    upper: 0.05
  amp_exponent:
    mean: 0.673
    sd: 0.0
    lower: 0.0
    upper: 1.5
  min_duration_s:
    mean: 0.202
    sd: 0.0
    lower: 0.02
    upper: 2.0
  curvature:
    mean: 0.03
    sd: 0.0
    lower: 0.0
    upper: 1.0
  visual_delay_s:
    mean: 0.1
    sd: 0.0
    lower: 0.0
    upper: 0.5
  gain_prior_sd:
    mean: 0.516398
    sd: 0.0
    lower: 0.0
    upper: 5.0
correlations: {}
