<!-- OAT quadrotor: the RotorS "hummingbird" (docs/math.md §9), "+" configuration.
     The rigid body, arm geometry and yaw-moment coefficient live in MuJoCo's own terms
     below; the rotor model that MuJoCo does not have (thrust k_f ω², first-order motor lag,
     speed limit, rotor drag) is read by oat/sim/vehicle.cc from the <custom> numerics.
     Each actuator's ctrl is one rotor's thrust [N]: the gear maps it to a force along the
     rotor axis and a reaction moment ±0.016 m × thrust about it. -->
<mujoco model="oat_hummingbird">
  <compiler angle="radian" inertiafromgeom="false"/>
  <!-- 2 kHz rigid-body physics with MuJoCo's RK4; no ground, no contacts: free flight. -->
  <option timestep="0.0005" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0">
    <flag contact="disable"/>
  </option>
  <custom>
    <numeric name="motor_constant" data="8.54858e-6"/>        <!-- k_f [N s²/rad²] -->
    <numeric name="time_constant_up" data="0.0125"/>          <!-- [s] -->
    <numeric name="time_constant_down" data="0.025"/>         <!-- [s] -->
    <numeric name="max_rotor_velocity" data="838"/>           <!-- [rad/s] -->
    <numeric name="rotor_drag_coefficient" data="8.06428e-5"/> <!-- [N s/m per rad/s] -->
  </custom>
  <worldbody>
    <body name="quadrotor" pos="0 0 0">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="0.716" diaginertia="0.007 0.007 0.012"/>
      <geom type="box" size="0.08 0.08 0.025" contype="0" conaffinity="0" rgba="0.2 0.2 0.2 1"/>
      <site name="imu" pos="0 0 0"/>
      <site name="rotor0" pos="0.17 0 0.01"/>
      <site name="rotor1" pos="0 0.17 0.01"/>
      <site name="rotor2" pos="-0.17 0 0.01"/>
      <site name="rotor3" pos="0 -0.17 0.01"/>
    </body>
  </worldbody>
  <actuator>
    <general name="rotor0" site="rotor0" gear="0 0 1 0 0 -0.016" ctrllimited="true" ctrlrange="0 6.00323"/>
    <general name="rotor1" site="rotor1" gear="0 0 1 0 0 0.016" ctrllimited="true" ctrlrange="0 6.00323"/>
    <general name="rotor2" site="rotor2" gear="0 0 1 0 0 -0.016" ctrllimited="true" ctrlrange="0 6.00323"/>
    <general name="rotor3" site="rotor3" gear="0 0 1 0 0 0.016" ctrllimited="true" ctrlrange="0 6.00323"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
  </sensor>
</mujoco>
