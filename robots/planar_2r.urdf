<?xml version="1.0" encoding="utf-8"?>
<!--
  Planar two-link arm (two revolute joints about z), the textbook 2R manipulator of MLS chapter 3.

  Dimensions (metres): l1 = 0.5, l2 = 0.3. The reachable positions form the annulus
  |l1 - l2| <= r <= l1 + l2 in the plane z = 0.

  Frames: every link frame is parallel to the base frame S at theta = 0, the arm points along +x, and each
  joint frame sits on its joint axis.
    omega_1 = omega_2 = (0, 0, 1), q_1 = (0, 0, 0), q_2 = (l1, 0, 0)
  Twists xi = (v, omega):  xi_1 = (0, 0, 0, 0, 0, 1),  xi_2 = (0, -l1, 0, 0, 0, 1)
  Tool frame T: g_st(0) = [I, (l1 + l2, 0, 0)].
  Closed form: g_st(theta) = [[c12, -s12, 0, l1 c1 + l2 c12],
                              [s12,  c12, 0, l1 s1 + l2 s12],
                              [0,    0,   1, 0             ],
                              [0,    0,   0, 1             ]]
  As a 6 x 2 twist Jacobian it has rank 2 everywhere: the stretched-out singularity (theta2 = 0 or pi) shows
  only in the planar position Jacobian.
-->
<robot name="planar_2r">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="tool"/>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="3"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="3"/>
  </joint>

  <joint name="tool_mount" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
