<?xml version="1.0" encoding="utf-8"?>
<!--
  Two revolute joints on one line, by design: both turn about the z axis of the base (MLS section 3.4,
  singularity case 1, "two collinear revolute joints"). Their twists are equal in every configuration, so the
  spatial Jacobian has rank 1 < 2 everywhere: every configuration is singular.

  Dimensions (metres): l0 = 0.4 (joint 2 sits l0 above joint 1 on the same axis), l1 = 0.5 (tool offset).

  Frames: every link frame is parallel to the base frame S at theta = 0, and each joint frame sits on its axis.
    omega_1 = omega_2 = (0, 0, 1), q_1 = (0, 0, 0), q_2 = (0, 0, l0)
  Twists xi = (v, omega):  xi_1 = xi_2 = (0, 0, 0, 0, 0, 1)
  Tool frame T: g_st(0) = [I, (l1, 0, l0)].
  Closed form: g_st(theta) = [[c12, -s12, 0, l1 c12],
                              [s12,  c12, 0, l1 s12],
                              [0,    0,   1, l0     ],
                              [0,    0,   0, 1      ]]
-->
<robot name="collinear_2r">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="tool"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="3"/>
  </joint>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="3"/>
  </joint>

  <joint name="tool_mount" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
</robot>
