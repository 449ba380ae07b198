# Contact thresholds from `hexa calibrate`: eps = median free-swing error + 150 mA.
# Valid for the setup below only; reference it as calibration.file in a config.
epsilon_ticks:
  lf: 144.5
  lm: 144.5
  lr: 144.5
  rf: 144.5
  rm: 144.5
  rr: 144.5
setup:
  detector: present-current
  unit: mA
  gait: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  swing_height_m: 0.065
  backend: sim
  margin_ticks: 150.0
legs:
  lf:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
  lm:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
  lr:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
  rf:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
  rm:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
  rr:
    epsilon_ticks: 144.5
    median_ticks: -5.38
    max_ticks: 86.08
    samples: 246
