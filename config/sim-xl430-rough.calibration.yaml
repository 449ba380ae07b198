# Contact thresholds from `hexa calibrate`: eps = median free-swing error + 16 ticks.
# Valid for the setup below only; reference it as calibration.file in a config.
epsilon_ticks:
  lf: 18.5
  lm: 18.5
  lr: 18.5
  rf: 18.5
  rm: 18.5
  rr: 18.5
setup:
  detector: predictive
  unit: ticks
  gait: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  swing_height_m: 0.065
  backend: sim
  margin_ticks: 16.0
legs:
  lf:
    epsilon_ticks: 18.5
    median_ticks: 2.5165881047041694
    max_ticks: 7.831737886843257
    samples: 261
  lm:
    epsilon_ticks: 18.5
    median_ticks: 2.2514453750604844
    max_ticks: 7.5365236982224815
    samples: 261
  lr:
    epsilon_ticks: 18.5
    median_ticks: 2.4208116726003936
    max_ticks: 7.831737886843257
    samples: 261
  rf:
    epsilon_ticks: 18.5
    median_ticks: 2.4298126528142348
    max_ticks: 6.645290371753617
    samples: 261
  rm:
    epsilon_ticks: 18.5
    median_ticks: 2.2514453750611665
    max_ticks: 7.825450934741411
    samples: 261
  rr:
    epsilon_ticks: 18.5
    median_ticks: 2.5245301943821232
    max_ticks: 7.831737886843257
    samples: 261
