# Contact thresholds from `hexa calibrate`: eps = median free-swing error + 3 ticks.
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
    median_ticks: 0.39399994812868044
    max_ticks: 2.6010258024963377
    samples: 258
  lm:
    epsilon_ticks: 4.5
    median_ticks: 0.370259260719763
    max_ticks: 2.6010258024963377
    samples: 258
  lr:
    epsilon_ticks: 4.5
    median_ticks: 0.38927870090441274
    max_ticks: 2.6010258024963377
    samples: 258
  rf:
    epsilon_ticks: 4.5
    median_ticks: 0.38508260432243446
    max_ticks: 2.6010258024959967
    samples: 258
  rm:
    epsilon_ticks: 4.5
    median_ticks: 0.3702592607200188
    max_ticks: 2.6010258024959967
    samples: 258
  rr:
    epsilon_ticks: 4.5
    median_ticks: 0.3939999481287373
    max_ticks: 2.6010258024959967
    samples: 258
