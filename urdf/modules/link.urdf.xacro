<?xml version="1.0"?>
<!-- Passive link or elbow module: a rigid body between two flanges. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="common.urdf.xacro"/>
  <xacro:macro name="mrr_link" params="name parent mount_xyz mount_rpy mass com ixx ixy ixz iyy iyz izz
                                      geom_xyz geom_rpy length radius flange_xyz flange_rpy material">
    <link name="${name}">
      <xacro:mrr_inertial mass="${mass}" com="${com}" ixx="${ixx}" ixy="${ixy}" ixz="${ixz}"
                          iyy="${iyy}" iyz="${iyz}" izz="${izz}"/>
      <xacro:mrr_cylinder xyz="${geom_xyz}" rpy="${geom_rpy}" length="${length}" radius="${radius}"
                          material="${material}"/>
    </link>
    <joint name="${name}_mount" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${mount_xyz}" rpy="${mount_rpy}"/>
    </joint>
    <xacro:mrr_frame name="${name}_flange" parent="${name}" xyz="${flange_xyz}" rpy="${flange_rpy}"/>
  </xacro:macro>
</robot>
