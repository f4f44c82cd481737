# The decision-grade study (docs/experiment.md): the paper's protocol (configs/paper.yaml)
# with 100 trials, a cost-matched random control and a sweep of acceleration budgets.
#   oat experiment configs/study.yaml -o out/study        (21 minutes on 2 cores)
# Every trial draws one random feasible trajectory from the fixed start to a random end and a
# perturbed extrinsic guess; every method starts from that trajectory and plans for that
# guess; every run flies the MuJoCo quadrotor, simulates the IMU and stereo camera and
# estimates with the MSCKF. `python3 -m oat.study` then writes statistics.csv and
# the statistics of report.md (docs/experiment_statistics.md): bootstrap intervals, paired
# Wilcoxon tests with Holm's correction, Spearman's rho of every metric with the error
# reached, and the cost-accuracy (Pareto) figure.
#
# Methods:
#   - the paper's four and OAT's two marginal planners (as configs/paper.yaml), unconstrained;
#   - random_matched*: random trajectories drawn uniformly among the feasible ones whose knot
#     acceleration cost is within 10 % of a planner's cost on the same trial ("is it the
#     metric, or just the motion?");
#   - random_x2/x4: the same at 2 and 4 times the trial's random trajectory's cost (8 times
#     lies beyond what the limits allow on some trials, or too close to it for the sampler);
#   - <planner>_b1/b2/b4/b8: each observability planner with its knot acceleration cost
#     bounded by 1, 2, 4, 8 times the trial's random trajectory's cost (an exact NLP
#     constraint), from random's own cost up to the unconstrained plans' (3-15x random).
#     The sweep flies at 400 landmarks only (`landmarks: [400]`), to keep the study within
#     30 minutes; remove those lines to fly it at every level;
#   - stochastic_landmarks[_b1]_<N>: the stochastic planner on the landmark model (docs/math.md
#     §13), planning for the N it flies at, free and held to random's cost.

experiment:
  trials: 100
  seed: 0
  landmarks: [4, 40, 400]
  jobs: 0
  sample_rate: 10          # [Hz] of the trajectory samples (figures only)

observability:             # the planners' defaults and the options of the recorded metrics
  order: 2
  window: 0.2
  selection: [p_IC]
  metric: {kind: trace}

methods:
  - {name: random, label: Random, paper: true, planner: none}
  - {name: mma, label: Min. Max. Accel., paper: true, planner: {method: mma}}
  - {name: deterministic, label: Deterministic, paper: true, planner: {method: deterministic}}
  - {name: stochastic, label: Stochastic, paper: true, planner: {method: stochastic}}
  - name: deterministic_marginal
    label: Deterministic (marginal p_IC)
    planner: {method: deterministic}
    observability: {metric: {marginal: true}}
  - name: stochastic_marginal
    label: Stochastic (marginal p_IC)
    planner: {method: stochastic}
    observability: {metric: {marginal: true}}
  - {name: random_matched, label: Random (cost of Deterministic), planner: none,
     match: {method: deterministic}}
  - {name: random_matched_stochastic, label: Random (cost of Stochastic), planner: none,
     match: {method: stochastic}}
  - {name: random_matched_deterministic_marginal, label: Random (cost of Det. marginal),
     planner: none, match: {method: deterministic_marginal}}
  - {name: random_matched_stochastic_marginal, label: Random (cost of Stoch. marginal),
     planner: none, match: {method: stochastic_marginal}}
  - {name: random_x2, label: Random (2x cost), planner: none, match: {factor: 2}}
  - {name: random_x4, label: Random (4x cost), planner: none, match: {factor: 4}}
  - name: deterministic_b1
    label: Deterministic (budget 1x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 1
  - name: deterministic_b2
    label: Deterministic (budget 2x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 2
  - name: deterministic_b4
    label: Deterministic (budget 4x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 4
  - name: deterministic_b8
    label: Deterministic (budget 8x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 8
  - name: stochastic_b1
    label: Stochastic (budget 1x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 1
  - name: stochastic_b2
    label: Stochastic (budget 2x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 2
  - name: stochastic_b4
    label: Stochastic (budget 4x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 4
  - name: stochastic_b8
    label: Stochastic (budget 8x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 8
  - name: deterministic_marginal_b1
    label: Det. marginal (budget 1x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 1
    observability: {metric: {marginal: true}}
  - name: deterministic_marginal_b2
    label: Det. marginal (budget 2x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 2
    observability: {metric: {marginal: true}}
  - name: deterministic_marginal_b4
    label: Det. marginal (budget 4x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 4
    observability: {metric: {marginal: true}}
  - name: deterministic_marginal_b8
    label: Det. marginal (budget 8x)
    planner: {method: deterministic}
    landmarks: [400]
    budget_factor: 8
    observability: {metric: {marginal: true}}
  - name: stochastic_marginal_b1
    label: Stoch. marginal (budget 1x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 1
    observability: {metric: {marginal: true}}
  - name: stochastic_marginal_b2
    label: Stoch. marginal (budget 2x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 2
    observability: {metric: {marginal: true}}
  - name: stochastic_marginal_b4
    label: Stoch. marginal (budget 4x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 4
    observability: {metric: {marginal: true}}
  - name: stochastic_marginal_b8
    label: Stoch. marginal (budget 8x)
    planner: {method: stochastic}
    landmarks: [400]
    budget_factor: 8
    observability: {metric: {marginal: true}}
  # The planners on the landmark model (docs/math.md §13), each planning for the landmark
  # count it flies at, on the A-optimal criterion (the predicted variance of p_IC); free and
  # held to the random trajectory's cost. 60 Ipopt iterations reach within 3 % of 300's.
  - name: stochastic_landmarks_4
    label: Stochastic (landmarks; A-opt.)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [4]
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}
  - name: stochastic_landmarks_40
    label: Stochastic (landmarks; A-opt.)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [40]
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}
  - name: stochastic_landmarks_400
    label: Stochastic (landmarks; A-opt.)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [400]
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}
  - name: stochastic_landmarks_b1_4
    label: Stoch. landmarks (budget 1x)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [4]
    budget_factor: 1
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}
  - name: stochastic_landmarks_b1_40
    label: Stoch. landmarks (budget 1x)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [40]
    budget_factor: 1
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}
  - name: stochastic_landmarks_b1_400
    label: Stoch. landmarks (budget 1x)
    planner: {method: stochastic, solver: {max_iterations: 60}}
    landmarks: [400]
    budget_factor: 1
    observability: {model: landmarks, metric: {kind: a_optimal, marginal: true}}


random_trajectory:         # the paper's fifteen knots; start (0, 0, 2, 0)
  num_control_points: 15
  knot_spacing: 0.5
  start: [0, 0, 2, 0]
  end_min: [-3, -3, 1, -1.5]
  end_max: [3, 3, 3, 1.5]

simulation:                # RotorS hummingbird, ADIS16448, the paper's stereo camera
  camera: {rate: 10, pixel_noise: 1}
  extrinsics:
    true: {p_IC: [0.1, 0, 0], q_IC: [-0.5, 0.5, -0.5, 0.5]}
    prior_std_p_IC: 0.05
    prior_std_q_IC: 0.017453292519943295

estimator:                 # the MSCKF (docs/estimation.md)
  calibrate_extrinsics: true
  max_clones: 11
