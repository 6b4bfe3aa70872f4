# Command: fittsbench calibrate all_times --model speed_accuracy --assisted --design 48 --iterations 4 --seed 0
# Data sha256: 04619f6762aa9a559a79a16d052c60086a1cb9b8c239bec1fea09f3e900c7594
# Population of the speed_accuracy operator fitted on one fold's training data only.
model: speed_accuracy
calibration:
  method: 'fittsbench validate --protocol: stage 1 gamma = 0 method of moments, stage 2 assistance parameters
    on the training assisted levels'
  fold: all
  train_participants:
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  - 10
  - 11
  - 12
  - 13
  - 14
  - 15
  - 16
  - 17
  - 18
  - 19
  - 20
  - 21
  - 22
  - 23
  - 24
  train_gammas:
  - 0.0
  - 0.4
  - 0.8
  test_participants:
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  - 10
  - 11
  - 12
  - 13
  - 14
  - 15
  - 16
  - 17
  - 18
  - 19
  - 20
  - 21
  - 22
  - 23
  - 24
  test_gammas:
  - 0.0
  - 0.4
  - 0.8
  options:
    design: 48
    iterations: 4
    seed: 0
    kinematics_weight: 1.0
  stage2:
    parameters:
    - primary_time_s
    - noise_floor_m
    - precision_exponent
    - gain_prior_sd
    - undershoot_exponent
    - drift_horizon_s
    moments:
    - MT R0.06-W0.01 gamma 0
    - MT R0.06-W0.02 gamma 0
    - MT R0.12-W0.01 gamma 0
    - MT R0.12-W0.02 gamma 0
    - MT R0.06-W0.01 gamma 0.4
    - MT R0.06-W0.02 gamma 0.4
    - MT R0.12-W0.01 gamma 0.4
    - MT R0.12-W0.02 gamma 0.4
    - MT R0.06-W0.01 gamma 0.8
    - MT R0.06-W0.02 gamma 0.8
    - MT R0.12-W0.01 gamma 0.8
    - MT R0.12-W0.02 gamma 0.8
    - peak-speed ratio gamma 0.4
    - single-peak fraction gamma 0.4
    - peak-speed ratio gamma 0.8
    - single-peak fraction gamma 0.8
    real:
    - 1.63829
    - 1.21772
    - 2.15987
    - 1.70013
    - 1.23687
    - 1.01056
    - 1.84632
    - 1.49151
    - 1.01223
    - 0.755662
    - 1.47569
    - 1.21532
    - 1.21868
    - 0.482143
    - 1.51967
    - 0.651786
    simulated:
    - 1.65655
    - 1.29953
    - 2.18007
    - 1.84828
    - 1.21892
    - 0.973399
    - 1.80644
    - 1.52163
    - 0.975476
    - 0.760595
    - 1.62885
    - 1.26164
    - 1.20302
    - 0.482887
    - 1.45
    - 0.613839
    history:
    - x:
      - 0.580367
      - 0.0133146
      - 0.3
      - 0.5
      - 1.0
      - 0.15
      moments:
      - 1.54015
      - 1.19954
      - 2.02035
      - 1.63983
      - 1.27021
      - 0.914702
      - 1.75304
      - 1.41039
      - 0.931083
      - 0.722375
      - 1.52476
      - 1.20661
      - 1.11976
      - 0.335565
      - 1.32119
      - 0.55878
    - x:
      - 0.692954
      - 0.0112354
      - 0.319182
      - 0.356809
      - 0.968649
      - 0.109945
      moments:
      - 1.6403
      - 1.2771
      - 2.13901
      - 1.80713
      - 1.2849
      - 0.982905
      - 1.81765
      - 1.525
      - 0.966423
      - 0.745268
      - 1.59279
      - 1.24167
      - 1.17644
      - 0.377232
      - 1.34209
      - 0.606399
    - x:
      - 0.716669
      - 0.00995185
      - 0.305645
      - 0.44463
      - 1.06396
      - 0.0606842
      moments:
      - 1.61961
      - 1.2917
      - 2.16978
      - 1.83879
      - 1.22117
      - 0.964714
      - 1.79176
      - 1.5083
      - 0.933679
      - 0.783417
      - 1.61241
      - 1.27544
      - 1.20383
      - 0.456845
      - 1.51668
      - 0.618304
    - x:
      - 0.73117
      - 0.0092086
      - 0.290819
      - 0.369612
      - 1.12305
      - 0.041173
      moments:
      - 1.65655
      - 1.29953
      - 2.18007
      - 1.84828
      - 1.21892
      - 0.973399
      - 1.80644
      - 1.52163
      - 0.975476
      - 0.760595
      - 1.62885
      - 1.26164
      - 1.20302
      - 0.482887
      - 1.45
      - 0.613839
  fittsbench_version: 0.1.0
parameters:
  primary_time_s:
    mean: 0.73117
    sd: 0.0822563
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
    mean: 0.0092086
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
    mean: 0.369612
    sd: 0.0
    lower: 0.0
    upper: 5.0
  precision_exponent:
    mean: 0.290819
    sd: 0.0
    lower: 0.0
    upper: 2.0
  cancel_s:
    mean: 0.1
    sd: 0.0
    lower: 0.02
    upper: 1.0
  undershoot_exponent:
    mean: 1.12305
    sd: 0.0
    lower: 0.0
    upper: 8.0
  drift_horizon_s:
    mean: 0.041173
    sd: 0.0
    lower: 0.0
    upper: 0.4
correlations: {}
