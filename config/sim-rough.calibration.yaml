# Contact thresholds from `hexa calibrate`: eps = median free-swing error + 3 ticks.
# Valid for the setup below only; reference it as calibration.file in a config.
epsilon_ticks:
  lf: 3.0
  lm: 3.0
  lr: 3.0
  rf: 3.0
  rm: 3.0
  rr: 3.0
setup:
  detector: predictive
  unit: ticks
  gait: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  swing_height_m: 0.05
  backend: sim
  margin_ticks: 3.0
legs:
  lf:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.3819455198896549
    samples: 165
  lm:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.3819455198896549
    samples: 165
  lr:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.3819455198896549
    samples: 165
  rf:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.381945519889598
    samples: 165
  rm:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.381945519889598
    samples: 165
  rr:
    epsilon_ticks: 3.0
    median_ticks: 0.0
    max_ticks: 1.381945519889598
    samples: 165
