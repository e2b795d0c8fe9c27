<?xml version="1.0"?>
<!-- arm9: written by tests/data/long_arms/make_long_arms.py from
     examples/robots/panda_mobile/panda_torso.urdf; 9 movable joints from base_link. -->
<!-- panda_torso: a Franka Panda-like 7-joint arm (joint origins and limits as
     Franka publishes them for the Panda) on a planar mobile base, raised by a prismatic torso (0 to 0.4 m): 8 arm joints from the base.
     Written for teamgrasp; collision geometry is primitive (cylinders around
     each link, boxes for the base, hand and fingers). The hand carries the
     long-stroke parallel fingers of examples/robots/youbot (0 to 0.030 m each,
     jaw 5 to 65 mm); the tool point is 0.1034 m beyond the flange, between the pads. -->
<robot name="arm9">
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed"><parent link="base_footprint"/><child link="base_link"/><origin xyz="0 0 0.10" rpy="0 0 0"/></joint>
  <link name="base_link">
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.60 0.45 0.30"/></geometry></collision>
  </link>
  <joint name="torso_twist_joint" type="revolute"><parent link="base_link"/><child link="torso_twist_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="100" velocity="0.5"/></joint>
  <link name="torso_twist_link"/>
  <joint name="torso_lift_joint" type="prismatic"><parent link="torso_twist_link"/><child link="torso_link"/>
    <origin xyz="-0.05 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="0.4" effort="500" velocity="0.1"/></joint>
  <link name="torso_link"><collision><origin xyz="0 0 -0.15" rpy="0 0 0"/><geometry><box size="0.16 0.16 0.30"/></geometry></collision></link>
  <joint name="panda_mount_joint" type="fixed"><parent link="torso_link"/><child link="panda_link0"/><origin xyz="0.05 0 0" rpy="0 0 0"/></joint>
  <link name="panda_link0">
    <collision><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute"><parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/></joint>
  <link name="panda_link1">
    <collision><origin xyz="0 0 -0.12" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.2"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute"><parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/></joint>
  <link name="panda_link2">
    <collision><origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>
  <joint name="panda_joint3" type="revolute"><parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/></joint>
  <link name="panda_link3">
    <collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute"><parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/></joint>
  <link name="panda_link4">
    <collision><origin xyz="0 0.06 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute"><parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.61"/></joint>
  <link name="panda_link5">
    <collision><origin xyz="0 0 -0.16" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.2"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute"><parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-0.0175" upper="3.7525" effort="87" velocity="2.61"/></joint>
  <link name="panda_link6">
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.05" length="0.08"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute"><parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.61"/></joint>
  <link name="panda_link7">
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.06"/></geometry></collision>
  </link>
  <joint name="panda_flange_joint" type="fixed"><parent link="panda_link7"/><child link="panda_hand"/><origin xyz="0 0 0.107" rpy="0 0 0"/></joint>
  <link name="panda_hand"><collision><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><box size="0.05 0.12 0.05"/></geometry></collision></link>
  <joint name="panda_finger_joint_l" type="prismatic"><parent link="panda_hand"/><child link="panda_finger_l"/>
    <origin xyz="0 0.0025 0.0634" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.030" effort="70" velocity="0.1"/></joint>
  <link name="panda_finger_l"><collision><origin xyz="0 0.005 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision></link>
  <joint name="panda_finger_joint_r" type="prismatic"><parent link="panda_hand"/><child link="panda_finger_r"/>
    <origin xyz="0 -0.0025 0.0634" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.030" effort="70" velocity="0.1"/></joint>
  <link name="panda_finger_r"><collision><origin xyz="0 -0.005 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.01 0.04"/></geometry></collision></link>
</robot>
