# Options of `oat metric --config configs/observability.yaml`: the built-in defaults, the
# paper's settings (r = 2, H = 0.2 s, J = tr of the p_IC block), and a nominal camera
# mounting (camera 10 cm ahead of the IMU, looking forward: z_C = x_I).
observability:
  method: deterministic          # deterministic (E2LOG) | stochastic (interval filter)
  order: 2                       # Lie derivative order r, 0..4
  window: 0.2                    # H [s]
  lie_method: auto               # auto | generic | closed_form
  selection: [p_IC]              # blocks: p_WI q_WI v_W b_g b_a p_IC q_IC
  metric:
    kind: trace                  # trace | min_eig | log_det | inverse_cond
    marginal: false              # true: Schur-complement (marginal) information
    log_det_epsilon: 1e-9
    marginal_regularization: 1e-10
  imu_rate: 400                  # [Hz] (stochastic)
  camera_rate: 10                # [Hz] (stochastic)
  imu_noise: {gyro: 3.39e-4, accel: 4e-3, gyro_bias: 3.88e-5, accel_bias: 6e-3}
  prior: {position: 1e-3, orientation: 1e-3, velocity: 1e-3, gyro_bias: 1e-2,
          accel_bias: 0.1, p_IC: 0.05, q_IC: 0.0174532925199433}
  weight_by_measurement_noise: false
  measurement_position_sigma: 0.01
  measurement_orientation_sigma: 0.01
nominal_extrinsics:
  p_IC: [0.1, 0, 0]              # [m]
  q_IC: [-0.5, 0.5, -0.5, 0.5]   # x, y, z, w: camera z along IMU x, camera x along -IMU y
