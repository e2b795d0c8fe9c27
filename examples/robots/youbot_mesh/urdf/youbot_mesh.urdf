<?xml version="1.0"?>
<!-- youbot_mesh: the long-stroke youBot of examples/robots/youbot/youbot.urdf
     (same joints, limits and dimensions), described as vendors publish robots:
     base_link is the root, 0.0815 m above the wheel contact (the problem sets
     /robots/base/height), and every visual and collision is a mesh behind a
     package:// URI. The meshes are made by ../make_youbot_meshes.py:
     COLLADA Z_UP (visuals), COLLADA Y_UP in link coordinates (base collision,
     finger visuals), COLLADA in millimetres (palm) and binary STL (arm links,
     wheels, finger collisions). Plus what real descriptions carry and
     teamgrasp ignores: inertials, a gazebo block, transmissions. -->
<robot name="youbot_mesh">
  <material name="youbot/orange"><color rgba="1.0 0.5 0.05 1"/></material>
  <material name="youbot/dark"><color rgba="0.1 0.1 0.1 1"/></material>
  <link name="base_link">
    <inertial><mass value="22.0"/><origin xyz="0 0 0"/><inertia ixx="0.5" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="1.0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/base.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/base_collision.dae"/></geometry></collision>
  </link>
  <joint name="wheel_joint_fl" type="continuous">
    <parent link="base_link"/><child link="wheel_link_fl"/>
    <origin xyz="0.228 0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="10"/>
  </joint>
  <link name="wheel_link_fl">
    <visual><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry><material name="youbot/dark"/></visual>
    <collision><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry></collision>
  </link>
  <joint name="wheel_joint_fr" type="continuous">
    <parent link="base_link"/><child link="wheel_link_fr"/>
    <origin xyz="0.228 -0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="10"/>
  </joint>
  <link name="wheel_link_fr">
    <visual><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry><material name="youbot/dark"/></visual>
    <collision><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry></collision>
  </link>
  <joint name="wheel_joint_bl" type="continuous">
    <parent link="base_link"/><child link="wheel_link_bl"/>
    <origin xyz="-0.228 0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="10"/>
  </joint>
  <link name="wheel_link_bl">
    <visual><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry><material name="youbot/dark"/></visual>
    <collision><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry></collision>
  </link>
  <joint name="wheel_joint_br" type="continuous">
    <parent link="base_link"/><child link="wheel_link_br"/>
    <origin xyz="-0.228 -0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="10"/>
  </joint>
  <link name="wheel_link_br">
    <visual><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry><material name="youbot/dark"/></visual>
    <collision><geometry><mesh filename="package://youbot_mesh/meshes/wheel.stl"/></geometry></collision>
  </link>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/><child link="arm_link_0"/>
    <origin xyz="0.143 0 0.046" rpy="0 0 0"/>
  </joint>
  <link name="arm_link_0">
    <inertial><mass value="0.961"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_0.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_0.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/><child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9395" upper="2.8905" effort="9.5" velocity="1.5"/>
  </joint>
  <link name="arm_link_1">
    <inertial><mass value="1.39"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_1.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_1.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.1244" upper="1.4835" effort="9.5" velocity="1.5"/>
  </joint>
  <link name="arm_link_2">
    <inertial><mass value="1.318"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_2.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_2.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 0 0.155" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.4784" upper="2.5325" effort="6.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_3">
    <inertial><mass value="0.821"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_3.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_3.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0.135" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.7668" upper="1.6401" effort="2.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_4">
    <inertial><mass value="0.769"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_4.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_4.stl"/></geometry></collision>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.130" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8128" upper="2.7182" effort="1.0" velocity="1.5"/>
  </joint>
  <link name="arm_link_5">
    <inertial><mass value="0.687"/><origin xyz="0 0 0"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_5.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/arm_link_5.stl"/></geometry></collision>
  </link>
  <!-- Gripper: palm (COLLADA in millimetres) and two fingers of one mesh,
       the right one turned by pi about z. Long-stroke fingers: each travels
       0 to 0.030 m, jaw gap 0.005 to 0.065 m; the inner faces are 5 mm apart
       at zero and the pads span z = 0.05 .. 0.09 m in the palm frame. -->
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/><child link="gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_palm_link">
    <visual><geometry><mesh filename="package://youbot_mesh/meshes/palm.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://youbot_mesh/meshes/palm.dae"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_l"/>
    <origin xyz="0 0.0025 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.030" effort="1" velocity="0.1"/>
  </joint>
  <link name="gripper_finger_link_l">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/finger.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="package://youbot_mesh/meshes/finger.stl"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_r"/>
    <origin xyz="0 -0.0025 0.05" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.030" effort="1" velocity="0.1"/>
  </joint>
  <link name="gripper_finger_link_r">
    <visual><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/><geometry><mesh filename="package://youbot_mesh/meshes/finger.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/><geometry><mesh filename="package://youbot_mesh/meshes/finger.stl"/></geometry></collision>
  </link>
  <gazebo reference="base_link"><material>Gazebo/Orange</material></gazebo>
  <transmission name="arm_trans_1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_1"><hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface></joint>
    <actuator name="arm_motor_1"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
</robot>
