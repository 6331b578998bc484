<?xml version="1.0"?>
<!--
  TULip-like reference biped for wpsynth.

  THIS IS NOT THE REAL TULIP. It is this project's own invention ("TULip-like"),
  built from the few numbers given in the technical report on the TU Delft /
  TU Eindhoven / University of Twente biped TUlip:
    * about 1.2 m tall, total mass about 15 kg;
    * 6 actuated DoF per leg: hip roll, pitch, yaw; knee pitch; ankle pitch, roll;
    * flat rectangular feet with toe and heel;
    * the upper body carries about 2/3 of the total mass, CoM near the "belly button".
  Everything else below is an ASSUMPTION made for this file:
    * base_link = pelvis + rigid upper body (torso, arms, head lumped), 10 kg,
      CoM 0.12 m above the hip-joint axes, inertia of a solid box 0.30 x 0.30 x 0.55 m
      centred on that CoM. Origin of base_link: pelvis centre at hip-axis height,
      x forward, y left, z up.
    * Legs: hip joints at y = +/-0.08 m (track width 0.16 m); hip yaw, roll and pitch
      axes intersect in one point (spherical hip, order yaw -> roll -> pitch);
      thigh 0.26 m, shank 0.26 m; ankle pitch and roll axes intersect, 0.06 m above
      the sole. Sole to hip axes 0.58 m; top of the head 0.62 m above the hip axes;
      total height 1.20 m with straight legs.
    * Leg masses (per leg 2.5 kg): hip yaw link 0.15, hip roll link 0.15, thigh 1.0,
      shank 0.75, ankle pitch link 0.10, foot 0.35 kg. Total 10 + 2 x 2.5 = 15 kg,
      upper body 2/3 of it. All inertias are those of the solid box / cylinder given in
      the comment of each <inertial> (the same primitive is used as geometry).
    * Foot: box 0.16 m long (toe 0.10 m ahead of the ankle axis, heel 0.06 m behind),
      0.09 m wide, 0.04 m thick, bottom face in the sole plane. Sole frames
      left_sole / right_sole: fixed joints from the ankle-roll link, origin in the sole
      plane straight below the ankle axis (z = -0.06), x towards the toe, z up.
    * Axis vectors are identical on both legs (yaw +z, roll +x, pitch +y). Hence the
      left<->right mirror map (y -> -y) is: pitch joints (hip_pitch, knee, ankle_pitch)
      sign +1; roll and yaw joints (hip_yaw, hip_roll, ankle_roll) sign -1; right limits
      of roll/yaw joints are the negated, swapped left limits.
    * Sign conventions: hip_pitch < 0 = hip flexion (thigh forward), knee > 0 = knee
      flexion, ankle_pitch < 0 = dorsiflexion (toes up relative to the shank);
      left hip_roll > 0 = abduction. Flat-foot crouch: hip_pitch = -k/2, knee = k,
      ankle_pitch = -k/2.
    * Limits (revolute): hip yaw +/-0.6 rad, hip roll -0.4..0.6 (left), hip pitch
      -1.8..0.8, knee 0..2.3, ankle pitch -1.0..0.8, ankle roll +/-0.5; velocity 8 rad/s;
      effort hip 40 N m, knee 50 N m, ankle pitch 40 N m, ankle roll 25 N m.
    * Visual/collision geometry: boxes and cylinders only, no meshes.
-->
<robot name="tulip">
  <material name="torso_grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="leg_blue"><color rgba="0.2 0.35 0.7 1"/></material>
  <material name="joint_dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="foot_black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="base_link">
    <!-- pelvis + upper body (torso, arms, head lumped), 10 kg, CoM 0.12 m above the hip axes; solid box 0.3 x 0.3 x 0.55 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.327083333" ixy="0" ixz="0" iyy="0.327083333" iyz="0" izz="0.15"/>
    </inertial>
    <!-- visual: pelvis -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.26 0.1"/>
      </geometry>
      <material name="torso_grey"/>
    </visual>
    <!-- visual: torso -->
    <visual>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry>
        <box size="0.24 0.3 0.36"/>
      </geometry>
      <material name="torso_grey"/>
    </visual>
    <!-- visual: neck -->
    <visual>
      <origin xyz="0 0 0.425" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.03"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
    <!-- visual: head -->
    <visual>
      <origin xyz="0 0 0.53" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.14 0.18"/>
      </geometry>
      <material name="torso_grey"/>
    </visual>
    <!-- visual: left arm -->
    <visual>
      <origin xyz="0 0.185 0.19" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.4"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <!-- visual: right arm -->
    <visual>
      <origin xyz="0 -0.185 0.19" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.4"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <!-- collision: torso and head only (kept clear of the thighs) -->
    <collision>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry>
        <box size="0.24 0.3 0.36"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.53" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.14 0.18"/>
      </geometry>
    </collision>
  </link>

  <!-- ============================ left leg ============================ -->
  <joint name="left_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" velocity="8" effort="40"/>
  </joint>
  <link name="left_hip_yaw_link">
    <!-- 0.15 kg; solid cylinder r = 0.04 m, h = 0.06 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.000105" ixy="0" ixz="0" iyy="0.000105" iyz="0" izz="0.00012"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.6" velocity="8" effort="40"/>
  </joint>
  <link name="left_hip_roll_link">
    <!-- 0.15 kg; solid box 0.08 x 0.06 x 0.06 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00009" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.06 0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="0.8" velocity="8" effort="40"/>
  </joint>
  <link name="left_hip_pitch_link">
    <!-- 1 kg; solid cylinder r = 0.035 m, h = 0.26 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.005939583" ixy="0" ixz="0" iyy="0.005939583" iyz="0" izz="0.0006125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.035" length="0.26"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.035" length="0.26"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_hip_pitch_link"/>
    <child link="left_knee_link"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.3" velocity="8" effort="50"/>
  </joint>
  <link name="left_knee_link">
    <!-- 0.75 kg; solid cylinder r = 0.03 m, h = 0.26 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="0.75"/>
      <inertia ixx="0.00439375" ixy="0" ixz="0" iyy="0.00439375" iyz="0" izz="0.0003375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.07"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.26"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.26"/>
      </geometry>
    </collision>
  </link>
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_knee_link"/>
    <child link="left_ankle_pitch_link"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="0.8" velocity="8" effort="40"/>
  </joint>
  <link name="left_ankle_pitch_link">
    <!-- 0.1 kg; solid box 0.04 x 0.06 x 0.04 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000043333" ixy="0" ixz="0" iyy="0.000026667" iyz="0" izz="0.000043333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_pitch_link"/>
    <child link="left_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" velocity="8" effort="25"/>
  </joint>
  <link name="left_ankle_roll_link">
    <!-- 0.35 kg; solid box 0.16 x 0.09 x 0.04 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000282917" ixy="0" ixz="0" iyy="0.000793333" iyz="0" izz="0.000982917"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.09 0.04"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.09 0.04"/>
      </geometry>
    </collision>
  </link>
  <!-- sole frame: sole plane, straight below the ankle axis, x to the toe, z up -->
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_ankle_roll_link"/>
    <child link="left_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="left_sole"/>

  <!-- ============================ right leg ============================ -->
  <joint name="right_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" velocity="8" effort="40"/>
  </joint>
  <link name="right_hip_yaw_link">
    <!-- 0.15 kg; solid cylinder r = 0.04 m, h = 0.06 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.000105" ixy="0" ixz="0" iyy="0.000105" iyz="0" izz="0.00012"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.4" velocity="8" effort="40"/>
  </joint>
  <link name="right_hip_roll_link">
    <!-- 0.15 kg; solid box 0.08 x 0.06 x 0.06 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00009" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.06 0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="0.8" velocity="8" effort="40"/>
  </joint>
  <link name="right_hip_pitch_link">
    <!-- 1 kg; solid cylinder r = 0.035 m, h = 0.26 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.005939583" ixy="0" ixz="0" iyy="0.005939583" iyz="0" izz="0.0006125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.035" length="0.26"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.035" length="0.26"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_hip_pitch_link"/>
    <child link="right_knee_link"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.3" velocity="8" effort="50"/>
  </joint>
  <link name="right_knee_link">
    <!-- 0.75 kg; solid cylinder r = 0.03 m, h = 0.26 m, axis z: Ixx = Iyy = m (3 r^2 + h^2)/12, Izz = m r^2/2 -->
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="0.75"/>
      <inertia ixx="0.00439375" ixy="0" ixz="0" iyy="0.00439375" iyz="0" izz="0.0003375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.07"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.26"/>
      </geometry>
      <material name="leg_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.26"/>
      </geometry>
    </collision>
  </link>
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_knee_link"/>
    <child link="right_ankle_pitch_link"/>
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="0.8" velocity="8" effort="40"/>
  </joint>
  <link name="right_ankle_pitch_link">
    <!-- 0.1 kg; solid box 0.04 x 0.06 x 0.04 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000043333" ixy="0" ixz="0" iyy="0.000026667" iyz="0" izz="0.000043333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.06"/>
      </geometry>
      <material name="joint_dark"/>
    </visual>
  </link>
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_pitch_link"/>
    <child link="right_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" velocity="8" effort="25"/>
  </joint>
  <link name="right_ankle_roll_link">
    <!-- 0.35 kg; solid box 0.16 x 0.09 x 0.04 m (x, y, z): I = m/12 (b^2+c^2, a^2+c^2, a^2+b^2) -->
    <inertial>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000282917" ixy="0" ixz="0" iyy="0.000793333" iyz="0" izz="0.000982917"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.09 0.04"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0.02 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.16 0.09 0.04"/>
      </geometry>
    </collision>
  </link>
  <!-- sole frame: sole plane, straight below the ankle axis, x to the toe, z up -->
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_ankle_roll_link"/>
    <child link="right_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="right_sole"/>

</robot>
