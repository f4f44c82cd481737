# Options of `oat metric --config configs/observability.yaml`: the built-in defaults, the
# paper's settings (r = 2, H = 0.2 s, J = tr of the p_IC block), and a nominal camera
# mounting (camera 10 cm ahead of the IMU, looking forward: z_C = x_I).
observability:
  method: deterministic          # deterministic (E2LOG) | stochastic (interval filter)
  model: pose                    # pose (the paper's) | landmarks (stereo pixels, docs/math.md §13)
  landmarks:                     # the landmark model's landmark distribution
    per_frame: 400               # N landmarks per frame
    min_depth: 5                 # [m] depth range they are spawned in
    max_depth: 7
    grid: 2                      # Gauss-Legendre nodes per axis: grid^3 representative landmarks
    prior_std: 100               # [m] each landmark's prior
    track_length: 0.4            # [s] how long a landmark is tracked (0: one window)
  order: 2                       # Lie derivative order r, 0..4
  window: 0.2                    # H [s]
  selection: [p_IC]              # blocks: p_WI q_WI v_W b_g b_a p_IC q_IC
  metric:
    kind: trace                  # trace | min_eig | log_det | inverse_cond | a_optimal
    marginal: false              # true: Schur-complement (marginal) information
    log_det_epsilon: 1e-9
    marginal_regularization: 1e-10
  weight_by_measurement_noise: false   # beyond the paper: weight by the pose-sensor noise
# The sensor rig the metric is computed for: the sections of a dataset's calibration.yaml
# (`oat metric --calibration DATASET/calibration.yaml` reads one instead). Every key is
# optional; these are the built-in defaults, the rig `oat defaults rig` prints and the
# simulator flies.
rig:
  imu: {rate: 400, gyro_noise_density: 3.39e-4, gyro_random_walk: 3.88e-5,
        accel_noise_density: 4e-3, accel_random_walk: 6e-3}   # used by the stochastic method
  camera: {rate: 10}                                         # W2's measurement times
  pose_sensor: {position_noise: 0.01, orientation_noise: 0.01}   # for the weighting
  extrinsics:
    initial:                     # the nominal T_IC the metric is evaluated at
      p_IC: [0.1, 0, 0]          # [m]
      q_IC: [-0.5, 0.5, -0.5, 0.5]   # x, y, z, w: camera z along IMU x, camera x along -IMU y
    prior_std_p_IC: 0.05         # [m] (stochastic: B_0 = P_0⁻¹)
    prior_std_q_IC: 0.0174532925199433
# The IMU state's prior σ, the estimator's (stochastic: B_0 = P_0⁻¹).
prior: {position: 1e-3, orientation: 1e-3, velocity: 1e-3, gyro_bias: 1e-2, accel_bias: 0.1}
