<?xml version="1.0"?>
<!-- payload_arm.xml as URDF: the paper's 3R arm (1.5, 1.5, 1.0 m; 10, 5, 1 kg thin rods) with a 1 kg payload
     (a sphere of 5 cm radius, 0.001 kg m^2) at the tip of the passive last link, in the horizontal plane.
     A URDF has no actuators: from_urdf(path, passive="wrist") names the passive joint. -->
<robot name="payload_arm">
  <link name="base"/>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.75 0 0"/><mass value="10"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="1.875" iyz="0" izz="1.875"/></inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="1.5 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.75 0 0"/><mass value="5"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="0.9375" iyz="0" izz="0.9375"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="1.5 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0.5 0 0"/><mass value="1"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/></inertial>
  </link>
  <joint name="payload_mount" type="fixed">
    <parent link="link3"/><child link="payload"/>
    <origin xyz="1 0 0"/>
  </joint>
  <link name="payload">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
</robot>
