<?xml version='1.0' encoding='UTF-8'?>
<robot name="three_link_biped">
  <link name="torso">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="torso_rod">
      <geometry>
        <cylinder radius="0.02" length="0.5"/>
      </geometry>
      <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
      <material name="torso">
        <color rgba="0.173 0.627 0.173 1.0"/>
      </material>
    </visual>
    <visual name="torso_mass">
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>
      <material name="torso">
        <color rgba="0.173 0.627 0.173 1.0"/>
      </material>
    </visual>
  </link>
  <link name="hip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="15.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="hip_mass">
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="hip">
        <color rgba="0.35 0.35 0.35 1.0"/>
      </material>
    </visual>
  </link>
  <link name="right_leg">
    <inertial>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="right_leg_rod">
      <geometry>
        <cylinder radius="0.025" length="1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
    <visual name="right_leg_mass">
      <geometry>
        <box size="0.08 0.05 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
  </link>
  <link name="right_foot">
    <visual name="right_foot_ball">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
  </link>
  <link name="left_leg">
    <inertial>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="left_leg_rod">
      <geometry>
        <cylinder radius="0.025" length="1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
    <visual name="left_leg_mass">
      <geometry>
        <box size="0.08 0.05 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
  </link>
  <link name="left_foot">
    <visual name="left_foot_ball">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="hip_fixed" type="fixed">
    <parent link="torso"/>
    <child link="hip"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="right_hip" type="revolute">
    <parent link="torso"/>
    <child link="right_leg"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="150.0" velocity="30.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_foot_fixed" type="fixed">
    <parent link="right_leg"/>
    <child link="right_foot"/>
    <origin xyz="0.0 0.0 -1.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <parent link="torso"/>
    <child link="left_leg"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="150.0" velocity="30.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_foot_fixed" type="fixed">
    <parent link="left_leg"/>
    <child link="left_foot"/>
    <origin xyz="0.0 0.0 -1.0" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
