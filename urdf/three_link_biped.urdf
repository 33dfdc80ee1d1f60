<?xml version='1.0' encoding='UTF-8'?>
<robot name="three_link_biped">
  <link name="stance_foot">
    <visual name="stance_foot_ball">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
  </link>
  <link name="stance_leg">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="stance_leg_rod">
      <geometry>
        <cylinder radius="0.025" length="1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
      </material>
    </visual>
    <visual name="stance_leg_mass">
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>
      <material name="stance_leg">
        <color rgba="0.122 0.467 0.706 1.0"/>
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
  <link name="swing_leg">
    <inertial>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="swing_leg_rod">
      <geometry>
        <cylinder radius="0.025" length="1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
    <visual name="swing_leg_mass">
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
  </link>
  <link name="swing_foot">
    <visual name="swing_foot_ball">
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="swing_leg">
        <color rgba="1.0 0.498 0.055 1.0"/>
      </material>
    </visual>
  </link>
  <link name="torso_link">
    <visual name="torso_rod">
      <geometry>
        <cylinder radius="0.02" length="0.5"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.25" rpy="0.0 -0.0 0.0"/>
      <material name="torso">
        <color rgba="0.173 0.627 0.173 1.0"/>
      </material>
    </visual>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="torso_mass">
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="torso">
        <color rgba="0.173 0.627 0.173 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="q1" type="revolute">
    <parent link="stance_foot"/>
    <child link="stance_leg"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="0.0" velocity="30.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="hip_fixed" type="fixed">
    <parent link="stance_leg"/>
    <child link="hip"/>
    <origin xyz="0.0 0.0 1.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="q2" type="revolute">
    <parent link="stance_leg"/>
    <child link="swing_leg"/>
    <origin xyz="0.0 0.0 1.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="150.0" velocity="30.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="swing_foot_fixed" type="fixed">
    <parent link="swing_leg"/>
    <child link="swing_foot"/>
    <origin xyz="0.0 0.0 -1.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="q3" type="revolute">
    <parent link="stance_leg"/>
    <child link="torso_link"/>
    <origin xyz="0.0 0.0 1.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="150.0" velocity="30.0" lower="0.0" upper="6.283185307179586"/>
  </joint>
  <joint name="torso_fixed" type="fixed">
    <parent link="torso_link"/>
    <child link="torso"/>
    <origin xyz="0.0 0.0 -0.5" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
