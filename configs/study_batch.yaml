# The study's headline under a second estimator (issue 17; docs/experiment.md, "Two
# estimators"): do the planners' gains hold under a batch calibrator?
#   oat experiment configs/study_batch.yaml -o out/study_batch     (about 30 minutes on 2 cores)
# 100 trials of configs/study.yaml's protocol (the same seed, so the same random
# trajectories, extrinsic guesses and sensor noise as its runs), at 40 and 400 landmarks per
# frame; every flight estimated by the MSCKF and by the batch estimator (Ceres: the whole
# flight at once, its marginal covariance, initialised from the IMU). Methods: random, the
# two observability planners held to random's own acceleration cost (the study's
# cost-matched headline), and the stochastic planner free with the random trajectory drawn at
# its cost (is it the metric, or the motion, under the batch too?).

experiment:
  trials: 100
  seed: 0
  landmarks: [40, 400]
  jobs: 0
  sample_rate: 10          # [Hz] of the trajectory samples (figures only)
  estimators: [msckf, batch]

observability:             # the planners' defaults and the options of the recorded metrics
  order: 2
  window: 0.2
  selection: [p_IC]
  metric: {kind: trace}

methods:
  - {name: random, label: Random, paper: true, planner: none}
  - {name: stochastic, label: Stochastic, paper: true, planner: {method: stochastic}}
  - {name: random_matched_stochastic, label: Random (cost of Stochastic), planner: none,
     match: {method: stochastic}}
  - name: deterministic_b1
    label: Deterministic (budget 1x)
    planner: {method: deterministic}
    budget_factor: 1
  - name: stochastic_b1
    label: Stochastic (budget 1x)
    planner: {method: stochastic}
    budget_factor: 1
