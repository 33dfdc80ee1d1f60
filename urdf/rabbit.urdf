<?xml version='1.0' encoding='UTF-8'?>
<robot name="rabbit">
  <link name="torso">
    <inertial>
      <origin xyz="0.0 0.0 0.24" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.33" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="torso_rod">
      <geometry>
        <cylinder radius="0.04" length="0.63"/>
      </geometry>
      <origin xyz="0.0 0.0 0.315" rpy="0.0 -0.0 0.0"/>
      <material name="torso">
        <color rgba="0.173 0.627 0.173 1.0"/>
      </material>
    </visual>
    <visual name="hip_ball">
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="hip">
        <color rgba="0.35 0.35 0.35 1.0"/>
      </material>
    </visual>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0.0 0.0 0.11" rpy="0.0 -0.0 0.0"/>
      <mass value="6.8"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.47" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="right_thigh_rod">
      <geometry>
        <cylinder radius="0.025" length="0.4"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
    <visual name="right_knee">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="hip">
        <color rgba="0.35 0.35 0.35 1.0"/>
      </material>
    </visual>
  </link>
  <link name="right_shin">
    <inertial>
      <origin xyz="0.0 0.0 0.24" rpy="0.0 -0.0 0.0"/>
      <mass value="3.2"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.2" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="right_shin_rod">
      <geometry>
        <cylinder radius="0.020000000000000004" length="0.4"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
    <visual name="right_toe">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0.0 0.0 0.11" rpy="0.0 -0.0 0.0"/>
      <mass value="6.8"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.47" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="left_thigh_rod">
      <geometry>
        <cylinder radius="0.025" length="0.4"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
    <visual name="left_knee">
      <geometry>
        <sphere radius="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="hip">
        <color rgba="0.35 0.35 0.35 1.0"/>
      </material>
    </visual>
  </link>
  <link name="left_shin">
    <inertial>
      <origin xyz="0.0 0.0 0.24" rpy="0.0 -0.0 0.0"/>
      <mass value="3.2"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.2" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="left_shin_rod">
      <geometry>
        <cylinder radius="0.020000000000000004" length="0.4"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
    <visual name="left_toe">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="q1_right" type="continuous">
    <parent link="torso"/>
    <child link="right_thigh"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="20.0"/>
  </joint>
  <joint name="q2_right" type="continuous">
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="20.0"/>
  </joint>
  <joint name="q1_left" type="continuous">
    <parent link="torso"/>
    <child link="left_thigh"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="20.0"/>
  </joint>
  <joint name="q2_left" type="continuous">
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="20.0"/>
  </joint>
</robot>
