<?xml version="1.0"?>
<!-- KUKA youBot with the stock gripper (each finger travels 0 to 0.0115 m):
     the same base, arm and finger geometry as youbot.urdf, only the finger
     joint limits differ (youbot.urdf mounts long-stroke fingers, 0 to 0.030 m).
     Omnidirectional base, 5-DOF arm, two-finger parallel gripper.
     Written for teamgrasp from public figures (examples/robots/youbot/README.md);
     collision geometry is primitive (boxes and cylinders).
     Arm joint zero = arm straight up; limits are a driver's soft limits. -->
<robot name="youbot_standard">
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.0815" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial><mass value="22.0"/><origin xyz="0 0 0"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="1.0"/></inertial>
    <visual><geometry><box size="0.570 0.360 0.100"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.570 0.360 0.100"/></geometry></collision>
  </link>

  <!-- Mecanum wheels (off the arm chain; held at zero for collision checks). -->
  <joint name="wheel_joint_fl" type="continuous">
    <parent link="base_link"/><child link="wheel_link_fl"/>
    <origin xyz="0.228 0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_link_fl">
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_joint_fr" type="continuous">
    <parent link="base_link"/><child link="wheel_link_fr"/>
    <origin xyz="0.228 -0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_link_fr">
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_joint_bl" type="continuous">
    <parent link="base_link"/><child link="wheel_link_bl"/>
    <origin xyz="-0.228 0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_link_bl">
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry></collision>
  </link>
  <joint name="wheel_joint_br" type="continuous">
    <parent link="base_link"/><child link="wheel_link_br"/>
    <origin xyz="-0.228 -0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_link_br">
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry></collision>
  </link>

  <!-- Arm mounting plate. -->
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/><child link="arm_link_0"/>
    <origin xyz="0.143 0 0.046" rpy="0 0 0"/>
  </joint>
  <link name="arm_link_0">
    <inertial><mass value="0.961"/><origin xyz="0 0 0.03"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><box size="0.15 0.12 0.08"/></geometry></collision>
  </link>

  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9395" upper="2.8905" effort="9.5" velocity="1.5"/>
  </joint>
  <link name="arm_link_1">
    <inertial><mass value="1.390"/><origin xyz="0 0 0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <collision><origin xyz="0.01 0 0.0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.06"/></geometry></collision>
  </link>

  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.1244" upper="1.4835" effort="9.5" velocity="1.5"/>
  </joint>
  <link name="arm_link_2">
    <inertial><mass value="1.318"/><origin xyz="0 0 0.075"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial>
    <!-- From the joint axis up, and a hub about the axis: a box reaching below
         the axis would clip arm_link_0 for arm_joint_2 within 37-53 degrees of
         upright and cut the joint's range in three (examples/robots/youbot/README.md). -->
    <collision><origin xyz="0 0 0.09" rpy="0 0 0"/><geometry><box size="0.05 0.07 0.18"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.02" length="0.07"/></geometry></collision>
  </link>

  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.4784" upper="2.5325" effort="6.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_3">
    <inertial><mass value="0.821"/><origin xyz="0 0 0.065"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.0675" rpy="0 0 0"/><geometry><box size="0.05 0.06 0.175"/></geometry></collision>
  </link>

  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.7668" upper="1.6401" effort="2.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_4">
    <inertial><mass value="0.769"/><origin xyz="0 0 0.05"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.055" rpy="0 0 0"/><geometry><box size="0.05 0.055 0.13"/></geometry></collision>
  </link>

  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.130" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8128" upper="2.7182" effort="1.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_5">
    <inertial><mass value="0.687"/><origin xyz="0 0 0.01"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.01" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.02"/></geometry></collision>
  </link>

  <!-- Gripper. Tool point 0.08 m beyond arm_link_5 (set in the problem file).
       Standard fingers: each travels 0 to 0.0115 m, jaw gap 0.005 to 0.028 m. -->
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/><child link="gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_palm_link">
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.04 0.10 0.03"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_l"/>
    <origin xyz="0 0.0025 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
  </joint>
  <link name="gripper_finger_link_l">
    <collision><origin xyz="0 0.005 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_r"/>
    <origin xyz="0 -0.0025 0.05" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
  </joint>
  <link name="gripper_finger_link_r">
    <collision><origin xyz="0 -0.005 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision>
  </link>
</robot>
