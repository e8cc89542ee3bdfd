<?xml version="1.0"?>
<!-- The two-link arm of arm2_vertical.toml as a URDF: links of 1 kg and 0.5 m in the x-y plane,
     joints about z (q1 from the x axis, q2 relative to link1), centre of mass at the middle,
     inertia m l^2/12 = 1/48 kg m^2 about it for rotations in the plane (a thin rod: 1e-4 about
     its own axis). The model file sets gravity down -y. -->
<robot name="arm2_vertical">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.020833333333333332" iyz="0" izz="0.020833333333333332"/>
    </inertial>
  </link>
  <joint name="q1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.020833333333333332" iyz="0" izz="0.020833333333333332"/>
    </inertial>
  </link>
  <joint name="q2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- the tip: the end of link2 -->
  <link name="tip"/>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.5 0 0"/>
  </joint>
</robot>
