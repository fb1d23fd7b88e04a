<?xml version="1.0"?>
<!--
  Robovie-M v2 (Vstone), a 22-servo kid-size humanoid, for the gaitlab
  Rapier simulation (loaded with the urdf-rs crate).

  Units: metres, kilograms, radians, N*m, rad/s.
  Frame: x forward, y to the robot's left, z up. Every joint and link origin
  has rpy="0 0 0", so in the standing pose every link frame is parallel to the
  world frame and a link's position is the sum of the joint origins from the
  root.

  Root link: pelvis. Its frame is at the centre of the pelvis box.
  SPAWN HEIGHT: place the pelvis frame at z = 0.212 m (x = y = 0, no
  rotation). With every joint angle at 0 (the standing pose: upright, legs
  straight, arms hanging at the sides) the foot soles then lie exactly at z = 0.

  Envelope in the standing pose: x -0.0325..0.0325 (65 mm, the feet use the
  full depth), y -0.112..0.112 (arms; limit 240 mm), z 0.000..0.290.
  Total mass 1.900 kg: pelvis 0.25, waist_link 0.05, torso 0.55,
  each leg 0.40, each arm 0.125.

  Joint names, axes and limits match fuzzy-nostd/src/joints.rs. The axes are
  the same on both sides (the sign convention is by direction, not
  inward/outward); a positive angle turns the child by the right-hand rule
  about <axis>:
    waist_roll   -x  upper body leans left     waist_pitch   +y  bends forward
    hip_yaw      +z  toes turn left            hip_roll      +x  leg swings left
    hip_pitch    -y  leg swings forward        knee_pitch    +y  knee bends, shin back
    ankle_pitch  -y  toes rise                 ankle_roll    +x  sole's left edge rises
    shoulder_pitch -y arm forward              shoulder_roll +x  arm swings left
    shoulder_yaw +z  upper arm turns left      elbow_pitch   -y  forearm rises forward

  Effort: 1.0 N*m (a ~10 kg*cm hobby servo) for every joint, except
  hip_pitch, knee_pitch and ankle_pitch at 1.2 N*m (the stronger servos that
  carry the body's weight in the sagittal plane). Velocity 6.0 rad/s for all
  (about 0.17 s per 60 degrees). The servo model's constants are in
  robovie-m.servos.toml.

  Geometry: one box per link (visual = collision), inertia of a solid box
  about its centre. In the standing pose no two boxes overlap (gaps >= 1 mm),
  but adjacent links touch as soon as joints move: disable contacts between
  jointed bodies (Rapier: GenericJoint contacts_enabled(false); the
  rapier3d-urdf loader's default) and preferably all self-collision
  (Multibody::set_self_contacts_enabled(false)).
  pi/2 is written 1.5707964, the shortest decimal that reads back as
  core::f32::consts::FRAC_PI_2; compare limits with joints.rs as f32.
  Check: python3 robots/tools/check_urdf.py
-->
<robot name="robovie-m">

  <!-- ================= root ================= -->

  <!-- hip-yaw servos, hip plate; z 0.197..0.227 -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="1.875000e-04" ixy="0" ixz="0" iyy="1.067708e-04" iyz="0" izz="2.567708e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.065 0.09 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.065 0.09 0.03"/></geometry>
    </collision>
  </link>

  <!-- ================= left leg (y > 0) ================= -->

  <!-- positive: the toes turn to the robot's left; axis point in the standing pose: (0, 0.03, 0.195) -->
  <joint name="left_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.03 -0.017" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- hip-yaw horn and bracket; z 0.186..0.196 -->
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="2.500000e-06" ixy="0" ixz="0" iyy="2.500000e-06" iyz="0" izz="4.500000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </collision>
  </link>
  <!-- positive: the leg swings to the robot's left; axis point in the standing pose: (0, 0.03, 0.18) -->
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 -0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- hip-roll/hip-pitch servo block; z 0.165..0.185 -->
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="8.480000e-06" ixy="0" ixz="0" iyy="1.000000e-05" iyz="0" izz="1.448000e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.04 0.036 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.04 0.036 0.02"/></geometry>
    </collision>
  </link>
  <!-- positive: the leg swings forward; axis point in the standing pose: (0, 0.03, 0.17) -->
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- thigh with knee servo; z 0.101..0.164 (hip to knee 70 mm) -->
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.057500e-05" ixy="0" ixz="0" iyy="4.270833e-05" iyz="0" izz="1.713333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.063"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.063"/></geometry>
    </collision>
  </link>
  <!-- positive: the knee bends (the shin swings back); axis point in the standing pose: (0, 0.03, 0.1) -->
  <joint name="left_knee_pitch" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- shin with ankle-pitch servo; z 0.038..0.099 (knee to ankle 70 mm) -->
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.850833e-05" ixy="0" ixz="0" iyy="4.064167e-05" iyz="0" izz="1.713333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.061"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.061"/></geometry>
    </collision>
  </link>
  <!-- positive: the toes rise; axis point in the standing pose: (0, 0.03, 0.03) -->
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shin"/>
    <child link="left_ankle_link"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- ankle block with ankle-roll servo; z 0.009..0.037 -->
  <link name="left_ankle_link">
    <inertial>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="6.466667e-06" ixy="0" ixz="0" iyy="7.946667e-06" iyz="0" izz="9.186667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <geometry><box size="0.04 0.034 0.028"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <geometry><box size="0.04 0.034 0.028"/></geometry>
    </collision>
  </link>
  <!-- positive: the sole tilts its left edge up; axis point in the standing pose: (0, 0.03, 0.018) -->
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.012" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- flat foot plate, sole at z = 0; z 0.000..0.008 -->
  <link name="left_foot">
    <inertial>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <mass value="0.07"/>
      <inertia ixx="1.381333e-05" ixy="0" ixz="0" iyy="2.501917e-05" iyz="0" izz="3.808583e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <geometry><box size="0.065 0.048 0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <geometry><box size="0.065 0.048 0.008"/></geometry>
    </collision>
  </link>

  <!-- ================= right leg (y < 0) ================= -->

  <!-- positive: the toes turn to the robot's left; axis point in the standing pose: (0, -0.03, 0.195) -->
  <joint name="right_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.03 -0.017" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- hip-yaw horn and bracket; z 0.186..0.196 -->
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="2.500000e-06" ixy="0" ixz="0" iyy="2.500000e-06" iyz="0" izz="4.500000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </collision>
  </link>
  <!-- positive: the leg swings to the robot's left; axis point in the standing pose: (0, -0.03, 0.18) -->
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 -0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- hip-roll/hip-pitch servo block; z 0.165..0.185 -->
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="8.480000e-06" ixy="0" ixz="0" iyy="1.000000e-05" iyz="0" izz="1.448000e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.04 0.036 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.04 0.036 0.02"/></geometry>
    </collision>
  </link>
  <!-- positive: the leg swings forward; axis point in the standing pose: (0, -0.03, 0.17) -->
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- thigh with knee servo; z 0.101..0.164 (hip to knee 70 mm) -->
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.057500e-05" ixy="0" ixz="0" iyy="4.270833e-05" iyz="0" izz="1.713333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.063"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.063"/></geometry>
    </collision>
  </link>
  <!-- positive: the knee bends (the shin swings back); axis point in the standing pose: (0, -0.03, 0.1) -->
  <joint name="right_knee_pitch" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- shin with ankle-pitch servo; z 0.038..0.099 (knee to ankle 70 mm) -->
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.850833e-05" ixy="0" ixz="0" iyy="4.064167e-05" iyz="0" izz="1.713333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.061"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0315" rpy="0 0 0"/>
      <geometry><box size="0.034 0.03 0.061"/></geometry>
    </collision>
  </link>
  <!-- positive: the toes rise; axis point in the standing pose: (0, -0.03, 0.03) -->
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shin"/>
    <child link="right_ankle_link"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.2" velocity="6.0"/>
  </joint>
  <!-- ankle block with ankle-roll servo; z 0.009..0.037 -->
  <link name="right_ankle_link">
    <inertial>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="6.466667e-06" ixy="0" ixz="0" iyy="7.946667e-06" iyz="0" izz="9.186667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <geometry><box size="0.04 0.034 0.028"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.007" rpy="0 0 0"/>
      <geometry><box size="0.04 0.034 0.028"/></geometry>
    </collision>
  </link>
  <!-- positive: the sole tilts its left edge up; axis point in the standing pose: (0, -0.03, 0.018) -->
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.012" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- flat foot plate, sole at z = 0; z 0.000..0.008 -->
  <link name="right_foot">
    <inertial>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <mass value="0.07"/>
      <inertia ixx="1.381333e-05" ixy="0" ixz="0" iyy="2.501917e-05" iyz="0" izz="3.808583e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <geometry><box size="0.065 0.048 0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.014" rpy="0 0 0"/>
      <geometry><box size="0.065 0.048 0.008"/></geometry>
    </collision>
  </link>

  <!-- ================= waist and torso ================= -->

  <!-- positive: the upper body leans to the robot's left; axis point in the standing pose: (0, 0, 0.23) -->
  <joint name="waist_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="waist_link"/>
    <origin xyz="0 0 0.018" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- waist bracket between the two waist servos; z 0.228..0.236 -->
  <link name="waist_link">
    <inertial>
      <origin xyz="0 0 0.002" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.933333e-06" ixy="0" ixz="0" iyy="6.933333e-06" iyz="0" izz="1.333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.002" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.002" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.008"/></geometry>
    </collision>
  </link>
  <!-- positive: the upper body bends forward; axis point in the standing pose: (0, 0, 0.234) -->
  <joint name="waist_pitch" type="revolute">
    <parent link="waist_link"/>
    <child link="torso"/>
    <origin xyz="0 0 0.004" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="1.0" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- chest, head, battery pack, boards, shoulder-pitch servos; z 0.237..0.290 -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.0295" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="6.833292e-04" ixy="0" ixz="0" iyy="3.223917e-04" iyz="0" izz="7.482292e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0295" rpy="0 0 0"/>
      <geometry><box size="0.065 0.11 0.053"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.0295" rpy="0 0 0"/>
      <geometry><box size="0.065 0.11 0.053"/></geometry>
    </collision>
  </link>

  <!-- ================= left arm (y > 0) ================= -->

  <!-- positive: the arm swings forward; axis point in the standing pose: (0, 0.07, 0.255) -->
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="left_shoulder_link"/>
    <origin xyz="0 0.07 0.021" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- shoulder-pitch horn and bracket; |y| 0.056..0.078 -->
  <link name="left_shoulder_link">
    <inertial>
      <origin xyz="0 -0.003 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="3.460000e-06" ixy="0" ixz="0" iyy="4.500000e-06" iyz="0" izz="3.460000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.022 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.022 0.03"/></geometry>
    </collision>
  </link>
  <!-- positive: the arm swings to the robot's left; axis point in the standing pose: (0, 0.082, 0.255) -->
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0.012 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- upper arm with shoulder-roll/yaw servos; |y| 0.080..0.112, z 0.205..0.265 -->
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0.014 -0.02" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.926667e-05" ixy="0" ixz="0" iyy="1.875000e-05" iyz="0" izz="8.016667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.014 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.03 0.032 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.014 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.03 0.032 0.06"/></geometry>
    </collision>
  </link>
  <!-- positive: the upper arm turns to the robot's left; axis point in the standing pose: (0, 0.096, 0.204) -->
  <joint name="left_shoulder_yaw" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_upper_arm_yaw_link"/>
    <origin xyz="0 0.014 -0.051" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- shoulder-yaw horn carrying the elbow servo; z 0.192..0.204 -->
  <link name="left_upper_arm_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.200000e-06" ixy="0" ixz="0" iyy="1.200000e-06" iyz="0" izz="1.920000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><box size="0.024 0.024 0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><box size="0.024 0.024 0.012"/></geometry>
    </collision>
  </link>
  <!-- positive: the elbow bends (the forearm rises forward); axis point in the standing pose: (0, 0.096, 0.192) -->
  <joint name="left_elbow_pitch" type="revolute">
    <parent link="left_upper_arm_yaw_link"/>
    <child link="left_forearm"/>
    <origin xyz="0 0 -0.012" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.05" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- forearm and hand, hanging; z 0.121..0.191 -->
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="1.161667e-05" ixy="0" ixz="0" iyy="1.161667e-05" iyz="0" izz="2.816667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.026 0.026 0.07"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.026 0.026 0.07"/></geometry>
    </collision>
  </link>

  <!-- ================= right arm (y < 0) ================= -->

  <!-- positive: the arm swings forward; axis point in the standing pose: (0, -0.07, 0.255) -->
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="right_shoulder_link"/>
    <origin xyz="0 -0.07 0.021" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- shoulder-pitch horn and bracket; |y| 0.056..0.078 -->
  <link name="right_shoulder_link">
    <inertial>
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="3.460000e-06" ixy="0" ixz="0" iyy="4.500000e-06" iyz="0" izz="3.460000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.022 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.022 0.03"/></geometry>
    </collision>
  </link>
  <!-- positive: the arm swings to the robot's left; axis point in the standing pose: (0, -0.082, 0.255) -->
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 -0.012 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- upper arm with shoulder-roll/yaw servos; |y| 0.080..0.112, z 0.205..0.265 -->
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 -0.014 -0.02" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.926667e-05" ixy="0" ixz="0" iyy="1.875000e-05" iyz="0" izz="8.016667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.014 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.03 0.032 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.014 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.03 0.032 0.06"/></geometry>
    </collision>
  </link>
  <!-- positive: the upper arm turns to the robot's left; axis point in the standing pose: (0, -0.096, 0.204) -->
  <joint name="right_shoulder_yaw" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_upper_arm_yaw_link"/>
    <origin xyz="0 -0.014 -0.051" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707964" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- shoulder-yaw horn carrying the elbow servo; z 0.192..0.204 -->
  <link name="right_upper_arm_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.200000e-06" ixy="0" ixz="0" iyy="1.200000e-06" iyz="0" izz="1.920000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><box size="0.024 0.024 0.012"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><box size="0.024 0.024 0.012"/></geometry>
    </collision>
  </link>
  <!-- positive: the elbow bends (the forearm rises forward); axis point in the standing pose: (0, -0.096, 0.192) -->
  <joint name="right_elbow_pitch" type="revolute">
    <parent link="right_upper_arm_yaw_link"/>
    <child link="right_forearm"/>
    <origin xyz="0 0 -0.012" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.05" upper="1.5707964" effort="1.0" velocity="6.0"/>
  </joint>
  <!-- forearm and hand, hanging; z 0.121..0.191 -->
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="1.161667e-05" ixy="0" ixz="0" iyy="1.161667e-05" iyz="0" izz="2.816667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.026 0.026 0.07"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.026 0.026 0.07"/></geometry>
    </collision>
  </link>
</robot>
