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
    stage1_design: 384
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
    - 1.6203
    - 1.2562
    - 2.11152
    - 1.72285
    - 1.30382
    - 0.959738
    - 1.79362
    - 1.45635
    - 1.02899
    - 0.737333
    - 1.55493
    - 1.21282
    - 0.129541
    - 0.12713
    - 1.1247
    - 0.34747
    - 1.37091
    - 0.573661
    history:
    - x:
      - 0.616198
      - 0.0136846
      - 0.3
      - 0.5
      - 1.0
      - 0.15
      - 0.1
      moments:
      - 1.62563
      - 1.25877
      - 2.11479
      - 1.72037
      - 1.31368
      - 0.96569
      - 1.79408
      - 1.46551
      - 1.00839
      - 0.73253
      - 1.57294
      - 1.21347
      - 0.127571
      - 0.117023
      - 1.11905
      - 0.334821
      - 1.30185
      - 0.55506
    - x:
      - 0.620819
      - 0.0135177
      - 0.29769
      - 0.50751
      - 1.13796
      - 0.15107
      - 0.100497
      moments:
      - 1.62862
      - 1.25728
      - 2.12127
      - 1.72266
      - 1.30287
      - 0.967839
      - 1.7944
      - 1.4611
      - 1.0281
      - 0.736143
      - 1.5642
      - 1.21344
      - 0.131024
      - 0.126154
      - 1.12457
      - 0.339286
      - 1.34603
      - 0.567708
    - x:
      - 0.620282
      - 0.0134538
      - 0.296873
      - 0.506128
      - 1.21982
      - 0.149469
      - 0.0986116
      moments:
      - 1.62519
      - 1.25658
      - 2.1114
      - 1.72126
      - 1.30593
      - 0.960601
      - 1.79395
      - 1.45664
      - 1.0268
      - 0.735256
      - 1.5628
      - 1.21218
      - 0.129424
      - 0.126025
      - 1.12419
      - 0.34375
      - 1.35046
      - 0.572917
    - x:
      - 0.620157
      - 0.013437
      - 0.296638
      - 0.508805
      - 1.21907
      - 0.149226
      - 0.0985258
      moments:
      - 1.6203
      - 1.2562
      - 2.11152
      - 1.72285
      - 1.30382
      - 0.959738
      - 1.79362
      - 1.45635
      - 1.02899
      - 0.737333
      - 1.55493
      - 1.21282
      - 0.129541
      - 0.12713
      - 1.1247
      - 0.34747
      - 1.37091
      - 0.573661
  fittsbench_version: 0.1.0
parameters:
  primary_time_s:
    mean: 0.620157
    sd: 0.114932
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
    mean: 0.013437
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
    mean: 0.508805
    sd: 0.0
    lower: 0.0
    upper: 5.0
  precision_exponent:
    mean: 0.296638
    sd: 0.0985258
    lower: 0.0
    upper: 2.0
  cancel_s:
    mean: 0.1
    sd: 0.0
    lower: 0.02
    upper: 1.0
  undershoot_exponent:
    mean: 1.21907
    sd: 0.0
    lower: 0.0
    upper: 8.0
  drift_horizon_s:
    mean: 0.149226
    sd: 0.0
    lower: 0.0
    upper: 0.4
correlations: {}
