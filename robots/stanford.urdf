<?xml version="1.0" encoding="utf-8"?>
<!--
  Stanford arm of Murray, Li & Sastry (MLS), Example 3.9 (its manipulator Jacobian): revolute waist and
  shoulder, a prismatic third joint that slides the boom along its length, then a wrist of three revolute
  joints whose axes meet at one point (R R P R R R).

  Dimensions (metres): l0 = 0.4 (shoulder height), l1 = 0.5 (shoulder to wrist centre at theta3 = 0).

  Frames follow the book: every link frame is parallel to the base frame S at theta = 0, the boom points along
  +y, and each joint frame sits on its joint axis, so the URDF origins are the book's points q_i.
    omega_1 = (0, 0, 1)    q_1 = (0, 0, 0)
    omega_2 = (-1, 0, 0)   q_2 = (0, 0, l0)
    v_3     = (0, 1, 0)                       (prismatic)
    omega_4 = (0, 0, 1)    q_w = (0, l1, l0)  (the wrist centre, on axes 4, 5 and 6)
    omega_5 = (-1, 0, 0)
    omega_6 = (0, 1, 0)
  Twists xi = (v, omega):
    xi_1 = (0, 0, 0, 0, 0, 1)            xi_2 = (0, -l0, 0, -1, 0, 0)
    xi_3 = (0, 1, 0, 0, 0, 0)            xi_4 = (l1, 0, 0, 0, 0, 1)
    xi_5 = (0, -l0, l1, -1, 0, 0)        xi_6 = (-l0, 0, 0, 0, 1, 0)
  Tool frame T at the wrist centre: g_st(0) = [I, (0, l1, l0)].
  Closed forms of g_st(theta) and of the spatial Jacobian (MLS Example 3.9) are in tests/textbook.py.
-->
<robot name="stanford">
  <link name="base_link"/>
  <link name="waist_link"/>
  <link name="shoulder_link"/>
  <link name="boom_link"/>
  <link name="wrist1_link"/>
  <link name="wrist2_link"/>
  <link name="wrist3_link"/>
  <link name="tool"/>

  <joint name="waist" type="revolute">
    <parent link="base_link"/>
    <child link="waist_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="2"/>
  </joint>

  <joint name="shoulder" type="revolute">
    <parent link="waist_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="100" velocity="2"/>
  </joint>

  <!-- theta3 lengthens the boom: the wrist centre is l1 + theta3 from the shoulder axis. -->
  <joint name="boom" type="prismatic">
    <parent link="shoulder_link"/>
    <child link="boom_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.5" effort="300" velocity="0.5"/>
  </joint>

  <joint name="wrist1" type="revolute">
    <parent link="boom_link"/>
    <child link="wrist1_link"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="4"/>
  </joint>

  <joint name="wrist2" type="revolute">
    <parent link="wrist1_link"/>
    <child link="wrist2_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.618" upper="2.618" effort="20" velocity="4"/>
  </joint>

  <joint name="wrist3" type="revolute">
    <parent link="wrist2_link"/>
    <child link="wrist3_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="4"/>
  </joint>

  <joint name="tool_mount" type="fixed">
    <parent link="wrist3_link"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
