# The time offset's validation (issue 32; docs/estimation.md, "Time offset"):
# configs/sensitivity.yaml's protocol with both budget-1 planners of configs/study.yaml,
# flown again with a 5 ms camera-IMU time offset alone and with the realistic preset, and
# estimated with t_d ignored and with t_d calibrated:
#   PYTHONPATH=build/release/python /usr/bin/python3 python/sensitivity.py \
#       configs/time_offset.yaml -o out/time_offset --effects ideal,time_offset,preset \
#       --time-offset
#   ... --estimator batch --effects ideal,time_offset --time-offset   (the batch estimator)

experiment:
  trials: 20
  seed: 0
  landmarks: [400]
  jobs: 0
  sample_rate: 10

observability:
  order: 2
  window: 0.2
  selection: [p_IC]
  metric: {kind: trace}

methods:
  - {name: random, label: Random, planner: none}
  - name: deterministic_b1
    label: Deterministic (budget 1x)
    planner: {method: deterministic}
    budget_factor: 1
  - name: stochastic_b1
    label: Stochastic (budget 1x)
    planner: {method: stochastic}
    budget_factor: 1

random_trajectory:
  num_control_points: 15
  knot_spacing: 0.5
  start: [0, 0, 2, 0]
  end_min: [-3, -3, 1, -1.5]
  end_max: [3, 3, 3, 1.5]

simulation:
  camera: {rate: 10, pixel_noise: 1}
  extrinsics:
    true: {p_IC: [0.1, 0, 0], q_IC: [-0.5, 0.5, -0.5, 0.5]}
    prior_std_p_IC: 0.05
    prior_std_q_IC: 0.017453292519943295

estimator:
  calibrate_extrinsics: true
  max_clones: 11
