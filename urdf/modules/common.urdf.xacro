<?xml version="1.0"?>
<!-- Shared pieces of the mrr-toolkit module templates: inertial block and materials. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="mrr_inertial" params="mass com ixx ixy ixz iyy iyz izz">
    <inertial>
      <origin xyz="${com}" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${ixx}" ixy="${ixy}" ixz="${ixz}" iyy="${iyy}" iyz="${iyz}" izz="${izz}"/>
    </inertial>
  </xacro:macro>

  <!-- A cylinder of the given length and radius, placed by origin (its axis is the local z). -->
  <xacro:macro name="mrr_cylinder" params="xyz rpy length radius material">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder length="${length}" radius="${radius}"/></geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder length="${length}" radius="${radius}"/></geometry>
    </collision>
  </xacro:macro>

  <!-- The same cylinder as visual only (no collision). -->
  <xacro:macro name="mrr_cylinder_visual" params="xyz rpy length radius material">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><cylinder length="${length}" radius="${radius}"/></geometry>
      <material name="${material}"/>
    </visual>
  </xacro:macro>

  <xacro:macro name="mrr_materials">
    <material name="mrr_base"><color rgba="0.35 0.35 0.38 1"/></material>
    <material name="mrr_housing"><color rgba="0.85 0.55 0.15 1"/></material>
    <material name="mrr_link"><color rgba="0.75 0.78 0.82 1"/></material>
    <material name="mrr_rotor"><color rgba="0.80 0.15 0.55 1"/></material>
    <material name="mrr_tool"><color rgba="0.20 0.45 0.80 1"/></material>
  </xacro:macro>

  <!-- A massless frame link attached rigidly to its parent. -->
  <xacro:macro name="mrr_frame" params="name parent xyz rpy">
    <link name="${name}"/>
    <joint name="${name}_fixed" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/>
    </joint>
  </xacro:macro>
</robot>
