experiment: {trials: 1}
rig:
  imu: {rate: 200}
  camera: {rate: 30}
  extrinsics: {true: {p_IC: [0.05, 0, 0]}}
methods:
  - {name: random, planner: none}
