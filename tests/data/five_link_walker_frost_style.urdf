<?xml version="1.0"?>
<!-- Planar five-link walker RABBIT, hand-written in the style of FROST's five_link_walker.urdf.
     Test fixture for biped-pin. SI units. The root link is the torso, whose origin is at the hip.
     Every link points along its own +z axis (with all joints at zero the legs point UP from the
     hip); every joint turns about +y. Inertias are about each link's COM, planar (iyy only).
     There are no foot/toe links or frames: the point foot is 0.4 m along each shin's +z axis.
     Joints and links are deliberately written in a shuffled order. -->
<robot name="five_link_walker">

  <material name="grey">
    <color rgba="0.6 0.6 0.6 1"/>
  </material>
  <material name="red">
    <color rgba="0.8 0.2 0.2 1"/>
  </material>
  <material name="blue">
    <color rgba="0.2 0.3 0.8 1"/>
  </material>

  <joint name="q2_left" type="continuous">
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <limit effort="150" velocity="20"/>
  </joint>

  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0.05 0.2" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.4"/>
      </geometry>
      <material name="red"/>
    </visual>
  </link>

  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="1.33" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.315" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.12 0.63"/>
      </geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="q1_right" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="right_thigh"/>
    <limit effort="150" velocity="20"/>
  </joint>

  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <mass value="6.8"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.05 0.2" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.4"/>
      </geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="q2_right" type="continuous">
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <limit effort="150" velocity="20"/>
  </joint>

  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.05 0.2" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.4"/>
      </geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="q1_left" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="left_thigh"/>
    <limit effort="150" velocity="20"/>
  </joint>

  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <mass value="6.8"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0.05 0.2" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.4"/>
      </geometry>
      <material name="red"/>
    </visual>
  </link>

</robot>
