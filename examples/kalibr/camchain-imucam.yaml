# A Kalibr camchain-imucam file, written by hand in the layout of Kalibr's wiki ("Yaml
# formats") with EuRoC-like numbers (the MAV's stereo pair, radtan lenses). T_cam_imu maps
# IMU-frame points into the camera frame; T_cn_cnm1 maps cam0-frame points into cam1.
cam0:
  T_cam_imu:
  - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.0652229095355]
  - [-0.999880929698, 0.0149672133247, 0.00375618835797, -0.0207063854927]
  - [0.00414029679422, 0.025715529948, 0.999660727178, -0.00805460246003]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
  timeshift_cam_imu: 0.0
cam1:
  T_cam_imu:
  - [0.0125552670891, 0.999598781151, -0.0253898008918, -0.0449019806825]
  - [-0.999755099723, 0.0130119051815, 0.0179005838253, -0.0205697712589]
  - [0.0182237714554, 0.0251588363115, 0.999517347078, -0.00863813512603]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [0.999997256477, 0.00231206719242, 0.000376008102351, -0.110073808127]
  - [-0.00231713572328, 0.999898048507, 0.0140898358467, 0.000399121547014]
  - [-0.000343393120589, -0.0140906684527, 0.999900662638, -0.000853702503351]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.555907e-05]
  distortion_model: radtan
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
  timeshift_cam_imu: 0.0
