<!-- The paper's 3R arm (links 1.5, 1.5, 1.0 m; 10, 5, 1 kg thin rods) in a horizontal plane, with a 1 kg
     payload (a sphere of 5 cm radius) at the tip of the passive last link.  The example of
     book/11_other_robots.md (issue 26); payload_arm.urdf is the same arm.  Gravity is MuJoCo's default,
     -z, along the joint axes: it does no work on the planar motion (g0 = 0, the paper's zero-gravity case). -->
<mujoco model="payload_arm">
  <compiler angle="radian" autolimits="false"/>
  <option timestep="0.001" integrator="RK4"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 0 1"/>
      <inertial pos="0.75 0 0" mass="10" diaginertia="1e-9 1.875 1.875"/>
      <geom type="capsule" fromto="0 0 0 1.5 0 0" size="0.04" mass="0"/>
      <body name="link2" pos="1.5 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1"/>
        <inertial pos="0.75 0 0" mass="5" diaginertia="1e-9 0.9375 0.9375"/>
        <geom type="capsule" fromto="0 0 0 1.5 0 0" size="0.03" mass="0"/>
        <body name="link3" pos="1.5 0 0">
          <joint name="wrist" type="hinge" axis="0 0 1"/>
          <inertial pos="0.5 0 0" mass="1" diaginertia="1e-9 0.08333333333333333 0.08333333333333333"/>
          <geom type="capsule" fromto="0 0 0 1 0 0" size="0.02" mass="0"/>
          <site name="tip" pos="1 0 0"/>
          <body name="payload" pos="1 0 0">
            <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
            <geom type="sphere" size="0.05" mass="0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="shoulder"/>
    <motor name="tau2" joint="elbow"/>
  </actuator>
</mujoco>
