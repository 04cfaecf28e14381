<?xml version="1.0"?>
<package format="2">
  <name>ur_description</name>
  <version>1.2.7</version>
  <description>A UR5 description for screw's tests, written to match ROS-Industrial's universal_robot ur_description (ROS 1): the same macro, properties and joint origins.</description>
  <license>BSD</license>
  <maintainer email="none@example.com">screw tests</maintainer>
  <buildtool_depend>catkin</buildtool_depend>
</package>
