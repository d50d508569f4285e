<?xml version="1.0"?>
<!-- Base module: the first body of every robot, with its output flange. The root of the tree is
     a link `world` without inertia (KDL and ROS tools want an inertia-free root; Gazebo and MuJoCo
     weld a link called world to the world), the base fixed to it. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="common.urdf.xacro"/>
  <xacro:macro name="mrr_base" params="name mass com ixx ixy ixz iyy iyz izz
                                      geom_xyz geom_rpy length radius flange_xyz flange_rpy">
    <link name="world"/>
    <joint name="world_to_${name}" type="fixed">
      <parent link="world"/>
      <child link="${name}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${name}">
      <xacro:mrr_inertial mass="${mass}" com="${com}" ixx="${ixx}" ixy="${ixy}" ixz="${ixz}"
                          iyy="${iyy}" iyz="${iyz}" izz="${izz}"/>
      <xacro:mrr_cylinder xyz="${geom_xyz}" rpy="${geom_rpy}" length="${length}" radius="${radius}"
                          material="mrr_base"/>
    </link>
    <xacro:mrr_frame name="${name}_flange" parent="${name}" xyz="${flange_xyz}" rpy="${flange_rpy}"/>
  </xacro:macro>
</robot>
