# A rig with issue 30's keys (oat rig import --kalibr examples/kalibr/camchain-imucam.yaml)
rig:
  sensor: stereo
  imu:
    rate: 200
    gyro_noise_density: 0.00016968
    gyro_random_walk: 1.9393e-05
    accel_noise_density: 0.002
    accel_random_walk: 0.003
    rostopic: /imu0
  camera:
    rate: 10
    width: 752
    height: 480
    intrinsics: [458.654, 457.296, 367.215, 248.375]
    baseline: 0.1100778421915743
    pixel_noise: 1
    model: pinhole
    distortion:
      model: radtan
      coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
    timeshift_cam_imu: 0
    rostopic: /cam0/image_raw
    right:
      width: 752
      height: 480
      intrinsics: [457.587, 456.134, 379.999, 255.238]
      distortion:
        model: radtan
        coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.555907e-05]
      p_C0C1: [0.1100741378002959, -0.00015661205439256227, 0.0008893827854302168]
      q_C0C1: [0.007045305760952951, -0.00017985489282119386, 0.0011573302459067705, 0.9999744956275906]
      timeshift_cam_imu: 0
      rostopic: /cam1/image_raw
  pose_sensor:
    position_noise: 0.01
    orientation_noise: 0.01
  extrinsics:
    true:
      p_IC: [-0.021640145497502303, -0.064676986767975, 0.00981073058949003]
      q_IC: [-0.007707179755538302, 0.01049932337058847, 0.7017528002920512, 0.7123014606690345]
    initial:
      p_IC: [-0.021640145497502303, -0.064676986767975, 0.00981073058949003]
      q_IC: [-0.007707179755538302, 0.01049932337058847, 0.7017528002920512, 0.7123014606690345]
    prior_std_p_IC: 0.05
    prior_std_q_IC: 0.017453292519943295
