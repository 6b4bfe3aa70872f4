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
    - precision_exponent.sd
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
    - SD of participant means gamma 0.4
    - SD of participant means gamma 0.8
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
    - 0.168085
    - 0.14682
    - 1.21868
    - 0.482143
    - 1.51967
    - 0.651786
    simulated:
    - 1.63644
    - 1.2592
    - 2.05891
    - 1.6859
    - 1.30997
    - 0.938548
    - 1.75969
    - 1.44465
    - 1.05311
    - 0.77725
    - 1.5741
    - 1.24455
    - 0.0991809
    - 0.151461
    - 1.15195
    - 0.34375
    - 1.47457
    - 0.545251
    history:
    - x:
      - 0.580367
      - 0.0133146
      - 0.3
      - 0.5
      - 1.0
      - 0.15
      - 0.1
      moments:
      - 1.53996
      - 1.19491
      - 2.03598
      - 1.63622
      - 1.26711
      - 0.933298
      - 1.75592
      - 1.41259
      - 0.927351
      - 0.725054
      - 1.55156
      - 1.20935
      - 0.100756
      - 0.0714765
      - 1.11967
      - 0.332589
      - 1.31546
      - 0.55506
    - x:
      - 0.597975
      - 0.0141335
      - 0.328117
      - 1.03685
      - 1.30304
      - 0.168597
      - 0.134498
      moments:
      - 1.63644
      - 1.2592
      - 2.05891
      - 1.6859
      - 1.30997
      - 0.938548
      - 1.75969
      - 1.44465
      - 1.05311
      - 0.77725
      - 1.5741
      - 1.24455
      - 0.0991809
      - 0.151461
      - 1.15195
      - 0.34375
      - 1.47457
      - 0.545251
  fittsbench_version: 0.1.0
parameters:
  primary_time_s:
    mean: 0.597975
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
    mean: 0.0141335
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
    mean: 1.03685
    sd: 0.0
    lower: 0.0
    upper: 5.0
  precision_exponent:
    mean: 0.328117
    sd: 0.134498
    lower: 0.0
    upper: 2.0
  cancel_s:
    mean: 0.1
    sd: 0.0
    lower: 0.02
    upper: 1.0
  undershoot_exponent:
    mean: 1.30304
    sd: 0.0
    lower: 0.0
    upper: 8.0
  drift_horizon_s:
    mean: 0.168597
    sd: 0.0
    lower: 0.0
    upper: 0.4
correlations: {}
