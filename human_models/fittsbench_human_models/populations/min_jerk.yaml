# Population of the min_jerk operator, calibrated by `fittsbench calibrate` on
# gamma = 0 movements only. Read by a scenario's `human.population`.
model: min_jerk
calibration:
  source: 'the study''s all_times files: 7 movements per trial, the first movement
    already dropped by the study; gamma = 0 rows only (672 rows, 24 participants)'
  rings:
  - R0.06-W0.01
  - R0.06-W0.02
  - R0.12-W0.01
  - R0.12-W0.02
  participants: 24
  surface_rmse_s: 0.1224
  fit_rmse_s: 0.1499
  trial_noise_sd:
    fitts_a_s: 0.4529
    fitts_b_s: 0.1447
parameters:
  fitts_a_s:
    mean: 0.09942
    sd: 0.2891
    lower: -0.6
    upper: 1.4
  fitts_b_s:
    mean: 0.35334
    sd: 0.13631
    lower: 0.05
    upper: 0.7
  reaction_s:
    mean: 0.12
    sd: 0.02
    lower: 0.0
    upper: 0.5
  correction_delay_s:
    mean: 0.12
    sd: 0.02
    lower: 0.02
    upper: 0.5
  endpoint_sd_s:
    mean: 0.09
    sd: 0.014
    lower: 0.0
    upper: 0.5
  min_duration_s:
    mean: 0.15
    sd: 0.0
    lower: 0.05
    upper: 1.0
  gain_learning_rate:
    mean: 0.5
    sd: 0.0
    lower: 0.0
    upper: 1.0
correlations:
  fitts_a_s,fitts_b_s: -0.6638
