<?xml version="1.0"?>
<!-- A real-style description: meshes behind package://, gazebo, transmission,
     sensor and material elements, links off the arm chain. Test data only. -->
<robot name="youbot_realstyle" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <material name="orange"><color rgba="1.0 0.5 0.0 1.0"/></material>
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <origin xyz="0 0 0.0815" rpy="0 0 0"/>
    <parent link="base_footprint"/><child link="base_link"/>
  </joint>
  <link name="base_link">
    <inertial><mass value="22.0"/><origin xyz="0 0 0"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.7" iyz="0" izz="1.0"/></inertial>
    <visual><geometry><mesh filename="package://youbot_description/meshes/base.dae"/></geometry>
      <material name="orange"/></visual>
    <collision><geometry><box size="0.570 0.360 0.100"/></geometry></collision>
  </link>
  <gazebo reference="base_link"><material>Gazebo/Orange</material></gazebo>

  <joint name="base_laser_front_joint" type="fixed">
    <origin xyz="0.3 0 -0.03" rpy="0 0 0"/>
    <parent link="base_link"/><child link="base_laser_front_link"/>
  </joint>
  <link name="base_laser_front_link">
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.02" length="0.04"/></geometry></collision>
  </link>
  <gazebo reference="base_laser_front_link">
    <sensor type="ray" name="laser"><update_rate>10</update_rate>
      <ray><scan><horizontal><samples>720</samples><min_angle>-2.0</min_angle><max_angle>2.0</max_angle></horizontal></scan>
        <range><min>0.05</min><max>5.6</max></range></ray></sensor>
  </gazebo>
  <sensor name="front_camera" update="30">
    <parent link="base_link"/><origin xyz="0.25 0 0.1" rpy="0 0 0"/>
    <camera><image width="640" height="480" hfov="1.5708" format="RGB8" near="0.01" far="50.0"/></camera>
  </sensor>

  <joint name="wheel_joint_fl" type="continuous">
    <origin xyz="0.228 0.158 -0.034" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <parent link="base_link"/><child link="wheel_link_fl"/>
  </joint>
  <link name="wheel_link_fl">
    <collision><origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.0475" length="0.05"/></geometry></collision>
  </link>
  <transmission name="wheel_trans_fl">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wheel_joint_fl"><hardwareInterface>VelocityJointInterface</hardwareInterface></joint>
    <actuator name="wheel_motor_fl"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>

  <joint name="arm_joint_0" type="fixed">
    <origin xyz="0.143 0 0.046" rpy="0 0 0"/>
    <parent link="base_link"/><child link="arm_link_0"/>
  </joint>
  <link name="arm_link_0">
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.15 0.12 0.08"/></geometry></collision>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <origin xyz="0.024 0 0.096" rpy="0 0 0.3"/><axis xyz="0 0 -1"/>
    <limit lower="-2.9395" upper="2.8905" effort="9.5" velocity="1.5"/>
    <safety_controller k_position="20" k_velocity="25" soft_lower_limit="-2.9" soft_upper_limit="2.85"/>
    <dynamics damping="0.1" friction="0.0"/>
    <parent link="arm_link_0"/><child link="arm_link_1"/>
  </joint>
  <link name="arm_link_1">
    <collision><geometry><mesh filename="package://youbot_description/meshes/arm_link_1.stl" scale="1 1 1"/></geometry></collision>
  </link>
  <transmission name="arm_trans_1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="arm_motor_1"><mechanicalReduction>156</mechanicalReduction></actuator>
  </transmission>
  <joint name="arm_joint_2" type="revolute">
    <origin xyz="0.033 0 0.019" rpy="0.1 -0.2 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.1244" upper="1.4835" effort="9.5" velocity="1.5"/>
    <parent link="arm_link_1"/><child link="arm_link_2"/>
  </joint>
  <link name="arm_link_2">
    <collision><origin xyz="0 0 0.0775"/><geometry><box size="0.05 0.07 0.205"/></geometry></collision>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <origin xyz="0 0 0.155" rpy="0 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.4784" upper="2.5325" effort="6.0" velocity="1.5"/>
    <parent link="arm_link_2"/><child link="arm_link_3"/>
  </joint>
  <link name="arm_link_3">
    <collision><origin xyz="0 0 0.0675"/><geometry><box size="0.05 0.06 0.175"/></geometry></collision>
  </link>
  <joint name="arm_joint_4" type="prismatic">
    <origin xyz="0 0 0.135" rpy="0 0.5 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.05" effort="2.0" velocity="1.5"/>
    <parent link="arm_link_3"/><child link="arm_link_4"/>
  </joint>
  <link name="arm_link_4">
    <collision><origin xyz="0 0 0.055"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="arm_joint_5" type="continuous">
    <origin xyz="-0.002 0 0.130" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <parent link="arm_link_4"/><child link="arm_link_5"/>
  </joint>
  <link name="arm_link_5"/>
  <joint name="gripper_palm_joint" type="fixed">
    <origin xyz="0 0 0.01" rpy="0 0 1.5707963267948966"/>
    <parent link="arm_link_5"/><child link="gripper_palm_link"/>
  </joint>
  <link name="gripper_palm_link">
    <collision><geometry><mesh filename="../meshes/palm.obj"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <origin xyz="0 0.0082 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_l"/>
  </joint>
  <link name="gripper_finger_link_l">
    <collision><origin xyz="0 0.005 0.02"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision>
  </link>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <origin xyz="0 -0.0082 0.05"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
    <parent link="gripper_palm_link"/><child link="gripper_finger_link_r"/>
  </joint>
  <link name="gripper_finger_link_r">
    <collision><origin xyz="0 -0.005 0.02"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision>
  </link>
  <gazebo><plugin name="ros_control" filename="libgazebo_ros_control.so"/></gazebo>
</robot>
