<?xml version="1.0"?>
<robot xmlns:xacro="http://wiki.ros.org/xacro" name="ur5">
  <xacro:arg name="joint_limited" default="false"/>
  <xacro:arg name="prefix" default=""/>

  <!-- ur5 -->
  <xacro:include filename="$(find ur_description)/urdf/ur5.urdf.xacro"/>

  <!-- arm -->
  <xacro:ur5_robot prefix="$(arg prefix)" joint_limited="$(arg joint_limited)"/>

  <link name="world"/>

  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="$(arg prefix)base_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
