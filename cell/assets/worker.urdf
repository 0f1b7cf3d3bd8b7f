<?xml version="1.0"?>
<!--
  fenceless: a standing worker, 1.75 m tall, 0.50 m wide across the arms (0.34 m torso),
  75 kg. One rigid body (fixed joints only), moved kinematically: the base frame `worker` is on
  the floor between the feet, z up, the person faces +x (arms at +-y). The base link's centre of
  mass is at its frame origin, so resetBasePositionAndOrientation places the feet frame exactly.

  Segments (heights above the floor, masses after common anthropometric tables, about
  37 % legs, 45 % trunk, 10 % arms, 8 % head and neck):
    legs   two boxes 0.16 (x) by 0.14 (y), z 0 to 0.88, 13.7 kg each (feet included); a 2D
           scanner plane at 0.1-0.4 m and leg-height range sensors see them
    torso  box 0.24 by 0.34, z 0.88 to 1.46 (hips to shoulders), 34 kg
    arms   hanging at the sides, boxes 0.09 by 0.08, z 0.70 (fingertips) to 1.44 (shoulder),
           centred at y = +-0.21, 3.75 kg each
    head   neck box z 1.46 to 1.54 and a sphere of radius 0.11 centred at z 1.64 (top 1.75), 6 kg
  Collision geometry: boxes and spheres only (rays hit the worker often).
-->
<robot name="worker">
  <material name="skin"><color rgba="0.9 0.75 0.62 1"/></material>
  <material name="shirt"><color rgba="0.2 0.45 0.8 1"/></material>
  <material name="trousers"><color rgba="0.2 0.2 0.3 1"/></material>

  <link name="worker">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <!-- legs: two boxes from the floor to the hips -->
  <joint name="legs_joint" type="fixed">
    <parent link="worker"/>
    <child link="legs"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="legs">
    <inertial>
      <origin xyz="0 0 0.44" rpy="0 0 0"/>
      <mass value="27.4"/>
      <inertia ixx="2.00203" ixy="0" ixz="0" iyy="1.82667" iyz="0" izz="0.292267"/>
    </inertial>
    <visual>
      <origin xyz="0 0.09 0.44" rpy="0 0 0"/>
      <geometry><box size="0.16 0.14 0.88"/></geometry>
      <material name="trousers"/>
    </visual>
    <collision>
      <origin xyz="0 0.09 0.44" rpy="0 0 0"/>
      <geometry><box size="0.16 0.14 0.88"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.09 0.44" rpy="0 0 0"/>
      <geometry><box size="0.16 0.14 0.88"/></geometry>
      <material name="trousers"/>
    </visual>
    <collision>
      <origin xyz="0 -0.09 0.44" rpy="0 0 0"/>
      <geometry><box size="0.16 0.14 0.88"/></geometry>
    </collision>
  </link>

  <!-- torso, hips to shoulders -->
  <joint name="torso_joint" type="fixed">
    <parent link="worker"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 1.17" rpy="0 0 0"/>
      <mass value="34"/>
      <inertia ixx="1.28067" ixy="0" ixz="0" iyy="1.11633" iyz="0" izz="0.490733"/>
    </inertial>
    <visual>
      <origin xyz="0 0 1.17" rpy="0 0 0"/>
      <geometry><box size="0.24 0.34 0.58"/></geometry>
      <material name="shirt"/>
    </visual>
    <collision>
      <origin xyz="0 0 1.17" rpy="0 0 0"/>
      <geometry><box size="0.24 0.34 0.58"/></geometry>
    </collision>
  </link>

  <!-- left arm hanging at the side, shoulder to fingertips -->
  <joint name="arm_left_joint" type="fixed">
    <parent link="worker"/>
    <child link="arm_left"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="arm_left">
    <inertial>
      <origin xyz="0 0.21 1.07" rpy="0 0 0"/>
      <mass value="3.75"/>
      <inertia ixx="0.170817" ixy="0" ixz="0" iyy="0.171341" iyz="0" izz="0.00447083"/>
    </inertial>
    <visual>
      <origin xyz="0 0.21 1.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.74"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0.21 1.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.74"/></geometry>
    </collision>
  </link>

  <!-- right arm hanging at the side, shoulder to fingertips -->
  <joint name="arm_right_joint" type="fixed">
    <parent link="worker"/>
    <child link="arm_right"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="arm_right">
    <inertial>
      <origin xyz="0 -0.21 1.07" rpy="0 0 0"/>
      <mass value="3.75"/>
      <inertia ixx="0.170817" ixy="0" ixz="0" iyy="0.171341" iyz="0" izz="0.00447083"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.21 1.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.74"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 -0.21 1.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.74"/></geometry>
    </collision>
  </link>

  <!-- neck and head, top at 1.75 m -->
  <joint name="head_joint" type="fixed">
    <parent link="worker"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0 0 1.62" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.02904" ixy="0" ixz="0" iyy="0.02904" iyz="0" izz="0.02904"/>
    </inertial>
    <visual>
      <origin xyz="0 0 1.5" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.08"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 1.5" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.08"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 1.64" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
      <material name="skin"/>
    </visual>
    <collision>
      <origin xyz="0 0 1.64" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
  </link>

</robot>
