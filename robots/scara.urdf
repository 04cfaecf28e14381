<?xml version="1.0" encoding="utf-8"?>
<!--
  SCARA manipulator of Murray, Li & Sastry (MLS), Example 3.1, Figure 3.3: three revolute joints about z,
  then a prismatic joint along z.

  Dimensions (metres): l0 = 0.4 (height of the tool plate), l1 = 0.5, l2 = 0.3 (the two arm links).

  Frames follow the book: every link frame is parallel to the base frame S at theta = 0, the arm points along
  +y, and each joint frame sits on its joint axis, so the URDF origins are the book's points q_i.
    omega_1 = omega_2 = omega_3 = (0, 0, 1), q_1 = (0, 0, 0), q_2 = (0, l1, 0), q_3 = (0, l1 + l2, 0)
    v_4 = (0, 0, 1)
  Twists xi = (v, omega):
    xi_1 = (0, 0, 0, 0, 0, 1)       xi_2 = (l1, 0, 0, 0, 0, 1)
    xi_3 = (l1 + l2, 0, 0, 0, 0, 1)  xi_4 = (0, 0, 1, 0, 0, 0)
  Tool frame T: g_st(0) = [I, (0, l1 + l2, l0)].
  Closed form (MLS Example 3.1):
    g_st(theta) = [[c123, -s123, 0, -l1 s1 - l2 s12],
                   [s123,  c123, 0,  l1 c1 + l2 c12],
                   [0,     0,    1,  l0 + theta4   ],
                   [0,     0,    0,  1             ]]
  The same closed form, and the spatial Jacobian of MLS section 3.4, are in tests/textbook.py.
-->
<robot name="scara">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="tool"/>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.618" effort="50" velocity="3"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.618" effort="30" velocity="3"/>
  </joint>

  <joint name="wrist" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="10" velocity="6"/>
  </joint>

  <!-- theta4 moves the tool plate along +z; at theta4 = 0 it is at height l0. -->
  <joint name="lift" type="prismatic">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0" effort="200" velocity="0.5"/>
  </joint>

  <joint name="tool_mount" type="fixed">
    <parent link="link4"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
