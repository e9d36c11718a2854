<?xml version="1.0"?>
<!-- Universal Robots UR5 (CB3) as a xacro macro file, written for dexspace from UR's
     published DH parameters (the same table as ur5.toml; see robots/SOURCES.md).
     Frames: base_link is DH frame 0 (on joint 1's axis, z up); tool0 is UR's tool
     flange frame. Lengths in m, angles in rad. Kinematics only: no meshes or inertia.
     `dexspace xacro` expands it without ROS (docs/ros.md). -->
<robot name="ur5-xacro" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- Prefix for every link and joint name, e.g. prefix:=left_ for a cell of two arms. -->
  <xacro:arg name="prefix" default=""/>
  <xacro:property name="prefix" value="$(arg prefix)"/>

  <!-- UR5 standard DH: T(i-1,i) = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i). -->
  <xacro:property name="d1" value="0.089159"/>
  <xacro:property name="a2" value="-0.425"/>
  <xacro:property name="a3" value="-0.39225"/>
  <xacro:property name="d4" value="0.10915"/>
  <xacro:property name="d5" value="0.09465"/>
  <xacro:property name="d6" value="0.0823"/>
  <!-- Working range of every joint, +-360 deg; maximum speed 180 deg/s (UR5 specification). -->
  <xacro:property name="range" value="${radians(360)}"/>
  <xacro:property name="speed" value="${radians(180)}"/>

  <!-- Joint `name` about z of its frame, which is the previous DH row's frame
       Tz(d) Tx(a) Rx(alpha) on the parent link. -->
  <xacro:macro name="dh_joint" params="name parent child effort d:=0 a:=0 alpha:=0">
    <link name="${prefix}${child}"/>
    <joint name="${prefix}${name}" type="revolute">
      <parent link="${prefix}${parent}"/>
      <child link="${prefix}${child}"/>
      <origin xyz="${a} 0 ${d}" rpy="${alpha} 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${-range}" upper="${range}" effort="${effort}" velocity="${speed}"/>
    </joint>
  </xacro:macro>

  <link name="${prefix}base_link"/>
  <xacro:dh_joint name="shoulder_pan_joint" parent="base_link" child="shoulder_link" effort="150"/>
  <xacro:dh_joint name="shoulder_lift_joint" parent="shoulder_link" child="upper_arm_link" effort="150"
                  d="${d1}" alpha="${pi/2}"/>
  <xacro:dh_joint name="elbow_joint" parent="upper_arm_link" child="forearm_link" effort="150" a="${a2}"/>
  <xacro:dh_joint name="wrist_1_joint" parent="forearm_link" child="wrist_1_link" effort="28" a="${a3}"/>
  <xacro:dh_joint name="wrist_2_joint" parent="wrist_1_link" child="wrist_2_link" effort="28"
                  d="${d4}" alpha="${pi/2}"/>
  <xacro:dh_joint name="wrist_3_joint" parent="wrist_2_link" child="wrist_3_link" effort="28"
                  d="${d5}" alpha="${-pi/2}"/>
  <!-- The flange: the last DH row, Tz(d6). -->
  <link name="${prefix}tool0"/>
  <joint name="${prefix}wrist_3-tool0" type="fixed">
    <parent link="${prefix}wrist_3_link"/>
    <child link="${prefix}tool0"/>
    <origin xyz="0 0 ${d6}" rpy="0 0 0"/>
  </joint>
</robot>
