# Contact thresholds from `hexa calibrate --margin 4`: eps = median free-swing error + 4 ticks
# (physics_dt 2.5 ms; the free-air peak in the rig test is 3.35 ticks, so the paper's + 3 = 3.5 is too low).
# Valid for the setup below only; reference it as calibration.file in a config.
epsilon_ticks:
  lf: 4.5
  lm: 4.5
  lr: 4.5
  rf: 4.5
  rm: 4.5
  rr: 4.5
setup:
  detector: predictive
  gait: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  swing_height_m: 0.065
  backend: sim
  margin_ticks: 4.0
legs:
  lf:
    epsilon_ticks: 4.5
    median_ticks: 0.48198531484104024
    max_ticks: 2.1464636726481103
    samples: 267
  lm:
    epsilon_ticks: 4.5
    median_ticks: 0.47398359976591564
    max_ticks: 2.1464636726481103
    samples: 267
  lr:
    epsilon_ticks: 4.5
    median_ticks: 0.4669501557583544
    max_ticks: 2.1464636726481103
    samples: 267
  rf:
    epsilon_ticks: 4.5
    median_ticks: 0.4864607564894641
    max_ticks: 2.1464636726481956
    samples: 267
  rm:
    epsilon_ticks: 4.5
    median_ticks: 0.46801553391190964
    max_ticks: 2.1464636726481956
    samples: 267
  rr:
    epsilon_ticks: 4.5
    median_ticks: 0.48198531484092655
    max_ticks: 2.1464636726481956
    samples: 267
