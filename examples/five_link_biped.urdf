<?xml version="1.0"?>
<!-- A five-link planar biped with RABBIT's masses, lengths and inertias (C. Chevallereau et al.,
     "RABBIT: a testbed for advanced control theory", IEEE Control Systems Magazine 23(5), 2003):
     the same robot as examples/five_link_biped_stairs.json. Motion in the x-z plane, joints about +y
     (a positive angle turns +z towards +x: clockwise from vertical, the robot walking towards +x).
     Torque limits (effort) assumed. -->
<robot name="five_link_biped">
  <link name="torso">
    <inertial><origin xyz="0 0 0.24"/><mass value="12.0"/>
      <inertia ixx="1.33" ixy="0" ixz="0" iyy="1.33" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="hip"/>
  <joint name="hip_point" type="fixed"><parent link="torso"/><child link="hip"/><origin xyz="0 0 0"/></joint>
  <link name="head"/>
  <joint name="head_point" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.625"/></joint>

  <link name="stance_thigh">
    <inertial><origin xyz="0 0 0.11"/><mass value="6.8"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.05"/></inertial>
  </link>
  <joint name="stance_hip" type="revolute"><parent link="torso"/><child link="stance_thigh"/>
    <origin xyz="0 0 0" rpy="0 3.141592653589793 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="150" velocity="20"/></joint>
  <link name="stance_shin">
    <inertial><origin xyz="0 0 0.24"/><mass value="3.2"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="stance_knee" type="revolute"><parent link="stance_thigh"/><child link="stance_shin"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="150" velocity="20"/></joint>
  <link name="stance_foot"/>
  <joint name="stance_foot_point" type="fixed"><parent link="stance_shin"/><child link="stance_foot"/><origin xyz="0 0 0.4"/></joint>

  <link name="swing_thigh">
    <inertial><origin xyz="0 0 0.11"/><mass value="6.8"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.05"/></inertial>
  </link>
  <joint name="swing_hip" type="revolute"><parent link="torso"/><child link="swing_thigh"/>
    <origin xyz="0 0 0" rpy="0 3.141592653589793 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="150" velocity="20"/></joint>
  <link name="swing_shin">
    <inertial><origin xyz="0 0 0.24"/><mass value="3.2"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="swing_knee" type="revolute"><parent link="swing_thigh"/><child link="swing_shin"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="150" velocity="20"/></joint>
  <link name="swing_foot"/>
  <joint name="swing_foot_point" type="fixed"><parent link="swing_shin"/><child link="swing_foot"/><origin xyz="0 0 0.4"/></joint>
</robot>
