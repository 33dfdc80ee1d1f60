<?xml version="1.0"?>
<robot name="awkward">
  <joint name="left_knee" type="continuous">
    <parent link="left_thigh"/><child link="left_shin"/>
    <origin xyz="0.02 0 -0.4" rpy="0 -0.3 0"/><axis xyz="0 -1 0"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <link name="left_shin">
    <inertial><origin xyz="0.01 0.005 -0.2" rpy="0.1 0.4 -0.2"/><mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.01"/></inertial>
  </link>
  <link name="left_thigh">
    <inertial><origin xyz="-0.01 0 -0.15" rpy="0 0.1 0"/><mass value="4"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/><child link="left_thigh"/>
    <origin xyz="0.03 0.1 -0.08" rpy="0 0.2 0"/><axis xyz="0 -1 0"/>
    <limit effort="100" velocity="10" lower="-3" upper="3"/>
  </joint>
  <link name="torso">
    <inertial><origin xyz="0.02 0 0.3" rpy="0 0 0"/><mass value="10"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.2"/></inertial>
  </link>
  <joint name="waist" type="revolute">
    <parent link="pelvis"/><child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit effort="50" velocity="10" lower="-1" upper="1"/>
  </joint>
  <joint name="right_knee" type="continuous">
    <parent link="right_thigh"/><child link="right_shin"/>
    <origin xyz="0.02 0 -0.4" rpy="0 -0.3 0"/><axis xyz="0 -1 0"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <link name="right_shin">
    <inertial><origin xyz="0.01 0.005 -0.2" rpy="0.1 0.4 -0.2"/><mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.01"/></inertial>
  </link>
  <link name="right_thigh">
    <inertial><origin xyz="-0.01 0 -0.15" rpy="0 0.1 0"/><mass value="4"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="right_hip" type="revolute">
    <parent link="pelvis"/><child link="right_thigh"/>
    <origin xyz="0.03 -0.1 -0.08" rpy="0 0.2 0"/><axis xyz="0 -1 0"/>
    <limit effort="100" velocity="10" lower="-3" upper="3"/>
  </joint>
  <link name="pelvis">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
