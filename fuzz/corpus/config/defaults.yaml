random_trajectory:
  seed: 0
  order: 5
  num_control_points: 15
  knot_spacing: 0.5
  t0: 0
  start: [0, 0, 2, 0]
  end_min: [-3, -3, 1, -1.5]
  end_max: [3, 3, 3, 1.5]
  excursion: [1, 1, 0.5, 0.5]
  shrink: 0.85
  max_attempts: 100
  limits:
    v_max: [2, 2, 1.5, 1.5]
    a_max: [4, 4, 3, 3]
    epsilon: [0.05, 0.05, 0.05, 0.05]
observability:
  method: deterministic
  model: pose
  landmarks:
    per_frame: 400
    min_depth: 5
    max_depth: 7
    grid: 2
    prior_std: 100
    track_length: 0.4
  order: 2
  window: 0.2
  selection: [p_IC]
  metric:
    kind: trace
    marginal: false
    log_det_epsilon: 1e-09
    marginal_regularization: 1e-10
  weight_by_measurement_noise: false
rig:
  sensor: stereo
  imu:
    rate: 400
    gyro_noise_density: 0.000339
    gyro_random_walk: 3.88e-05
    accel_noise_density: 0.004
    accel_random_walk: 0.006
  camera:
    rate: 10
    width: 752
    height: 480
    intrinsics: [458.654, 457.296, 367.215, 248.375]
    baseline: 0.11
    pixel_noise: 1
  pose_sensor:
    position_noise: 0.01
    orientation_noise: 0.01
  extrinsics:
    true:
      p_IC: [0, 0, 0]
      q_IC: [0, 0, 0, 1]
    initial:
      p_IC: [0, 0, 0]
      q_IC: [0, 0, 0, 1]
    prior_std_p_IC: 0.05
    prior_std_q_IC: 0.017453292519943295
prior:
  position: 0.001
  orientation: 0.001
  velocity: 0.001
  gyro_bias: 0.01
  accel_bias: 0.1
planner:
  method: deterministic
  acceleration_weight: 0
  acceleration_axis_weights: [1, 1, 1, 1]
  accel_budget: 0
  fix_yaw: false
  limits:
    v_max: [2, 2, 1.5, 1.5]
    a_max: [4, 4, 3, 3]
    epsilon: [0.05, 0.05, 0.05, 0.05]
  solver:
    tolerance: 1e-06
    acceptable_tolerance: 1e-04
    constraint_tolerance: 1e-08
    max_iterations: 300
    max_cpu_time: 60
    lbfgs_memory: 6
    exact_hessian_if_quadratic: true
    print_level: 0
    derivative_test: false
    derivative_test_perturbation: 1e-08
    scale_objective: true
    output_file: ""
simulation:
  model_file: ""
  sensor: stereo
  seed: 0
  landmarks_per_frame: 400
  min_depth: 5
  max_depth: 7
  min_visible_depth: 0.1
  max_spawn_attempts: 1000
  initial_gyro_bias: [0, 0, 0]
  initial_accel_bias: [0, 0, 0]
  imu:
    rate: 400
    gyro_noise_density: 0.000339
    gyro_random_walk: 3.88e-05
    accel_noise_density: 0.004
    accel_random_walk: 0.006
  camera:
    rate: 10
    width: 752
    height: 480
    intrinsics: [458.654, 457.296, 367.215, 248.375]
    baseline: 0.11
    pixel_noise: 1
  pose_sensor:
    position_noise: 0.01
    orientation_noise: 0.01
  extrinsics:
    true:
      p_IC: [0.1, 0, 0]
      q_IC: [-0.5, 0.5, -0.5, 0.5]
    prior_std_p_IC: 0.05
    prior_std_q_IC: 0.017453292519943295
  controller:
    position_gain: [4, 4, 4]
    velocity_gain: [2.7, 2.7, 2.7]
    attitude_gain: [2, 3, 0.15]
    angular_rate_gain: [0.4, 0.52, 0.18]
    drag_compensation: true
estimator:
  calibrate_extrinsics: true
  max_clones: 11
  first_estimates_jacobians: true
  pixel_noise_scale: 1
  prior:
    position: 0.001
    orientation: 0.001
    velocity: 0.001
    gyro_bias: 0.01
    accel_bias: 0.1
  propagation:
    max_imu_gap_periods: 5
    gap_policy: propagate
    gap_noise_inflation: 10
    noise_scale: 1
  update:
    chi2_confidence: 0.95
    chi2_multiplier: 1
    min_track_clones: 2
    compression: normal_equations
    triangulation:
      max_iterations: 10
      max_condition: 10000
      min_depth: 0.1
      max_depth: 100
      max_rms_reprojection_error: 4
  pose_ekf:
    chi2_gate: false
    chi2_confidence: 0.999
    noise_scale: 1

