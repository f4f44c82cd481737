# A rectified stereo pair in Kalibr's camchain-imucam layout, written by hand: both cameras
# with one pinhole model and no distortion, cam1 0.11 m along cam0's x with the same
# orientation, cam0 looking along the IMU's x (z_C = x_I, x_C = -y_I) 0.1 m ahead of it.
# What OAT simulates and estimates today (docs/file_formats.md, "Kalibr").
cam0:
  T_cam_imu:
  - [0.0, -1.0, 0.0, 0.0]
  - [0.0, 0.0, -1.0, 0.0]
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_rect
  timeshift_cam_imu: 0.0
cam1:
  T_cam_imu:
  - [0.0, -1.0, 0.0, -0.11]
  - [0.0, 0.0, -1.0, 0.0]
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.11]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam1/image_rect
  timeshift_cam_imu: 0.0
