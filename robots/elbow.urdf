<?xml version="1.0" encoding="utf-8"?>
<!--
  Six degree of freedom elbow manipulator of Murray, Li & Sastry (MLS), Example 3.2, Figure 3.4:
  waist, shoulder and elbow joints, then a wrist of three revolute joints whose axes meet at one point.

  Dimensions (metres): l0 = 0.4 (shoulder height), l1 = 0.5 (upper arm), l2 = 0.3 (forearm, elbow to wrist centre).

  Frames follow the book: every link frame is parallel to the base frame S at theta = 0, the arm points along
  +y, and each joint frame sits on its joint axis, so the URDF origins are the book's points q_i.
    omega_1 = (0, 0, 1)    q_1 = (0, 0, 0)
    omega_2 = (-1, 0, 0)   q_2 = (0, 0, l0)
    omega_3 = (-1, 0, 0)   q_3 = (0, l1, l0)
    omega_4 = (0, 0, 1)    q_w = (0, l1 + l2, l0)   (the wrist centre, on axes 4, 5 and 6)
    omega_5 = (-1, 0, 0)
    omega_6 = (0, 1, 0)
  Twists xi_i = (-omega_i x q_i, omega_i):
    xi_1 = (0, 0, 0, 0, 0, 1)                xi_2 = (0, -l0, 0, -1, 0, 0)
    xi_3 = (0, -l0, l1, -1, 0, 0)            xi_4 = (l1 + l2, 0, 0, 0, 0, 1)
    xi_5 = (0, -l0, l1 + l2, -1, 0, 0)       xi_6 = (-l0, 0, 0, 0, 1, 0)
  Tool frame T at the wrist centre: g_st(0) = [I, (0, l1 + l2, l0)].
  Closed forms of g_st(theta) and of the spatial Jacobian are in tests/textbook.py.
-->
<robot name="elbow">
  <link name="base_link"/>
  <link name="waist_link"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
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
    <child link="upper_arm"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="2"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-2.618" upper="2.618" effort="60" velocity="2"/>
  </joint>

  <joint name="wrist1" type="revolute">
    <parent link="forearm"/>
    <child link="wrist1_link"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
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
