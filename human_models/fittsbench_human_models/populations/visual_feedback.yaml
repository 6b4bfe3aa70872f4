# Population of the visual_feedback operator, calibrated by `fittsbench calibrate` on
# gamma = 0 movements only. Read by a scenario's `human.population`.
model: visual_feedback
calibration:
  source: 'the study''s all_times files: 7 movements per trial, the first movement
    already dropped by the study; gamma = 0 rows only (672 rows, 24 participants)'
  rings:
  - R0.06-W0.01
  - R0.06-W0.02
  - R0.12-W0.01
  - R0.12-W0.02
  participants: 24
  surface_rmse_s: 0.0453
  fit_rmse_s: 0.1331
  trial_noise_sd:
    tau_s: 0.0922
    margin_w: 0.6854
parameters:
  tau_s:
    mean: 0.89394
    sd: 0.29989
    lower: 0.25
    upper: 1.6
  margin_w:
    mean: 2.03516
    sd: 1.79026
    lower: 0.0
    upper: 5.0
  visual_delay_s:
    mean: 0.12
    sd: 0.0
    lower: 0.0
    upper: 0.4
  reaction_s:
    mean: 0.15
    sd: 0.0
    lower: 0.0
    upper: 0.6
  limb_tau_s:
    mean: 0.04
    sd: 0.0
    lower: 0.005
    upper: 0.2
  motor_noise:
    mean: 0.2
    sd: 0.0
    lower: 0.0
    upper: 1.0
  noise_corr_s:
    mean: 0.1
    sd: 0.0
    lower: 0.01
    upper: 1.0
  max_speed_mps:
    mean: 0.5
    sd: 0.0
    lower: 0.05
    upper: 5.0
  visual_weight:
    mean: 0.5
    sd: 0.0
    lower: 0.0
    upper: 1.0
  gain_learning_rate:
    mean: 0.5
    sd: 0.0
    lower: 0.0
    upper: 1.0
correlations:
  tau_s,margin_w: 0.8746
