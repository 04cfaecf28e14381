<?xml version="1.0"?>
<robot xmlns:xacro="http://wiki.ros.org/xacro">
  <!-- Kinematics of the UR5 as ur_description's ur5.urdf.xacro writes them (meshes, inertias and the
       transmissions left out: screw reads kinematics only) -->
  <xacro:property name="pi" value="3.14159265"/>

  <xacro:macro name="ur5_robot" params="prefix joint_limited
     shoulder_pan_lower_limit:=${-pi} shoulder_pan_upper_limit:=${pi}
     shoulder_lift_lower_limit:=${-pi} shoulder_lift_upper_limit:=${pi}
     elbow_joint_lower_limit:=${-pi} elbow_joint_upper_limit:=${pi}
     wrist_1_lower_limit:=${-pi} wrist_1_upper_limit:=${pi}
     wrist_2_lower_limit:=${-pi} wrist_2_upper_limit:=${pi}
     wrist_3_lower_limit:=${-pi} wrist_3_upper_limit:=${pi}">

    <!-- Kinematic model: the UR5's DH parameters -->
    <xacro:property name="d1" value="0.089159"/>
    <xacro:property name="a2" value="-0.42500"/>
    <xacro:property name="a3" value="-0.39225"/>
    <xacro:property name="d4" value="0.10915"/>
    <xacro:property name="d5" value="0.09465"/>
    <xacro:property name="d6" value="0.0823"/>

    <!-- Arbitrary offsets for shoulder/elbow joints -->
    <xacro:property name="shoulder_offset" value="0.13585"/>
    <xacro:property name="elbow_offset" value="-0.1197"/>

    <!-- link lengths used in the model -->
    <xacro:property name="shoulder_height" value="${d1}"/>
    <xacro:property name="upper_arm_length" value="${-a2}"/>
    <xacro:property name="forearm_length" value="${-a3}"/>
    <xacro:property name="wrist_1_length" value="${d4 - elbow_offset - shoulder_offset}"/>
    <xacro:property name="wrist_2_length" value="${d5}"/>
    <xacro:property name="wrist_3_length" value="${d6}"/>

    <link name="${prefix}base_link"/>

    <joint name="${prefix}shoulder_pan_joint" type="revolute">
      <parent link="${prefix}base_link"/>
      <child link="${prefix}shoulder_link"/>
      <origin xyz="0.0 0.0 ${shoulder_height}" rpy="0.0 0.0 0.0"/>
      <axis xyz="0 0 1"/>
      <xacro:unless value="${joint_limited}">
        <limit lower="${-2.0 * pi}" upper="${2.0 * pi}" effort="150.0" velocity="3.15"/>
      </xacro:unless>
      <xacro:if value="${joint_limited}">
        <limit lower="${shoulder_pan_lower_limit}" upper="${shoulder_pan_upper_limit}" effort="150.0" velocity="3.15"/>
      </xacro:if>
    </joint>
    <link name="${prefix}shoulder_link"/>

    <joint name="${prefix}shoulder_lift_joint" type="revolute">
      <parent link="${prefix}shoulder_link"/>
      <child link="${prefix}upper_arm_link"/>
      <origin xyz="0.0 ${shoulder_offset} 0.0" rpy="0.0 ${pi / 2.0} 0.0"/>
      <axis xyz="0 1 0"/>
      <xacro:unless value="${joint_limited}">
        <limit lower="${-2.0 * pi}" upper="${2.0 * pi}" effort="150.0" velocity="3.15"/>
      </xacro:unless>
      <xacro:if value="${joint_limited}">
        <limit lower="${shoulder_lift_lower_limit}" upper="${shoulder_lift_upper_limit}" effort="150.0" velocity="3.15"/>
      </xacro:if>
    </joint>
    <link name="${prefix}upper_arm_link"/>

    <joint name="${prefix}elbow_joint" type="revolute">
      <parent link="${prefix}upper_arm_link"/>
      <child link="${prefix}forearm_link"/>
      <origin xyz="0.0 ${elbow_offset} ${upper_arm_length}" rpy="0.0 0.0 0.0"/>
      <axis xyz="0 1 0"/>
      <xacro:unless value="${joint_limited}">
        <limit lower="${-pi}" upper="${pi}" effort="150.0" velocity="3.15"/>
      </xacro:unless>
      <xacro:if value="${joint_limited}">
        <limit lower="${elbow_joint_lower_limit}" upper="${elbow_joint_upper_limit}" effort="150.0" velocity="3.15"/>
      </xacro:if>
    </joint>
    <link name="${prefix}forearm_link"/>

    <joint name="${prefix}wrist_1_joint" type="revolute">
      <parent link="${prefix}forearm_link"/>
      <child link="${prefix}wrist_1_link"/>
      <origin xyz="0.0 0.0 ${forearm_length}" rpy="0.0 ${pi / 2.0} 0.0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${wrist_1_lower_limit}" upper="${wrist_1_upper_limit}" effort="28.0" velocity="3.2"/>
    </joint>
    <link name="${prefix}wrist_1_link"/>

    <joint name="${prefix}wrist_2_joint" type="revolute">
      <parent link="${prefix}wrist_1_link"/>
      <child link="${prefix}wrist_2_link"/>
      <origin xyz="0.0 ${wrist_1_length} 0.0" rpy="0.0 0.0 0.0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${wrist_2_lower_limit}" upper="${wrist_2_upper_limit}" effort="28.0" velocity="3.2"/>
    </joint>
    <link name="${prefix}wrist_2_link"/>

    <joint name="${prefix}wrist_3_joint" type="revolute">
      <parent link="${prefix}wrist_2_link"/>
      <child link="${prefix}wrist_3_link"/>
      <origin xyz="0.0 0.0 ${wrist_2_length}" rpy="0.0 0.0 0.0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${wrist_3_lower_limit}" upper="${wrist_3_upper_limit}" effort="28.0" velocity="3.2"/>
    </joint>
    <link name="${prefix}wrist_3_link"/>

    <joint name="${prefix}ee_fixed_joint" type="fixed">
      <parent link="${prefix}wrist_3_link"/>
      <child link="${prefix}ee_link"/>
      <origin xyz="0.0 ${wrist_3_length} 0.0" rpy="0.0 0.0 ${pi/2.0}"/>
    </joint>
    <link name="${prefix}ee_link"/>

    <!-- ROS-Industrial 'base' frame - base_link to UR 'Base' Coordinates transform -->
    <link name="${prefix}base"/>
    <joint name="${prefix}base_link-base_fixed_joint" type="fixed">
      <origin xyz="0 0 0" rpy="0 0 ${-pi}"/>
      <parent link="${prefix}base_link"/>
      <child link="${prefix}base"/>
    </joint>

    <!-- Frame coincident with all-zeros TCP on UR controller -->
    <link name="${prefix}tool0"/>
    <joint name="${prefix}wrist_3_link-tool0_fixed_joint" type="fixed">
      <origin xyz="0 ${wrist_3_length} 0" rpy="${pi/-2.0} 0 0"/>
      <parent link="${prefix}wrist_3_link"/>
      <child link="${prefix}tool0"/>
    </joint>
  </xacro:macro>
</robot>
