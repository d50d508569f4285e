<?xml version="1.0"?>
<!-- Joint module: housing (rigid with the previous module's flange), rotor behind a gear reducer,
     joint torque sensor, output link and output flange.

     Frames: ${name}_housing = the previous flange moved by the mounting (mount_xyz, mount_rpy);
     joint ${name} turns ${name}_link about `axis` in the housing frame; the rotor ${name}_rotor sits
     on the housing side at rotor_xyz/rotor_rpy (its local z is the actual rotor axis) and turns
     gear_ratio times as fast as the joint, which the mimic element states exactly. The torque sensor
     sits between the reducer and the output link: it measures the joint-axis torque that the module
     passes to everything outboard.

     The rotor joint is `revolute` with wide limits, not `continuous`: Pinocchio (4.1) refuses a
     continuous joint that mimics a revolute one (their configuration sizes differ, 2 and 1).
     The rotor has no collision geometry (it is inside the housing). The output link's collision
     cylinder is moved along the joint axis (tube_xyz) so that a plane normal to the axis separates
     it from the previous body at every angle (mrr_toolkit/collision_layout.py); the housing is drawn
     around both. Joint dynamics: damping = gear * b and friction = gear * f_c (joint side) from the
     datasheet's nominal motor-side friction; stiction above f_c, its decay and f_q do not fit URDF.
     The transmission carries both the ROS 2 keys (plugin, role, mechanical_reduction) and the
     ROS 1 keys (type, hardwareInterface, mechanicalReduction). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="common.urdf.xacro"/>
  <xacro:macro name="mrr_joint_module"
               params="name parent mount_xyz mount_rpy axis lower upper velocity effort damping friction
                       mass com ixx ixy ixz iyy iyz izz
                       link_xyz link_rpy link_length link_radius
                       housing_xyz housing_length housing_radius housing_rpy
                       flange_xyz flange_rpy
                       rotor_xyz rotor_rpy rotor_mass rotor_axial rotor_transverse rotor_length
                       rotor_radius gear_ratio motor_limit rotor_velocity">
    <xacro:mrr_frame name="${name}_housing" parent="${parent}" xyz="${mount_xyz}" rpy="${mount_rpy}"/>

    <link name="${name}_rotor">
      <xacro:mrr_inertial mass="${rotor_mass}" com="0 0 0" ixx="${rotor_transverse}" ixy="0" ixz="0"
                          iyy="${rotor_transverse}" iyz="0" izz="${rotor_axial}"/>
      <xacro:mrr_cylinder_visual xyz="0 0 0" rpy="0 0 0" length="${rotor_length}"
                                 radius="${rotor_radius}" material="mrr_rotor"/>
    </link>
    <joint name="${name}_rotor_joint" type="revolute">
      <parent link="${name}_housing"/>
      <child link="${name}_rotor"/>
      <origin xyz="${rotor_xyz}" rpy="${rotor_rpy}"/>
      <axis xyz="0 0 1"/>
      <limit lower="-1e9" upper="1e9" velocity="${rotor_velocity}" effort="${motor_limit}"/>
      <mimic joint="${name}" multiplier="${gear_ratio}" offset="0"/>
    </joint>

    <link name="${name}_link">
      <xacro:mrr_inertial mass="${mass}" com="${com}" ixx="${ixx}" ixy="${ixy}" ixz="${ixz}"
                          iyy="${iyy}" iyz="${iyz}" izz="${izz}"/>
      <xacro:mrr_cylinder_visual xyz="${housing_xyz}" rpy="${housing_rpy}" length="${housing_length}"
                                 radius="${housing_radius}" material="mrr_housing"/>
      <xacro:mrr_cylinder xyz="${link_xyz}" rpy="${link_rpy}" length="${link_length}"
                          radius="${link_radius}" material="mrr_link"/>
    </link>
    <joint name="${name}" type="revolute">
      <parent link="${name}_housing"/>
      <child link="${name}_link"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="${lower}" upper="${upper}" velocity="${velocity}" effort="${effort}"/>
      <dynamics damping="${damping}" friction="${friction}"/>
    </joint>
    <xacro:mrr_frame name="${name}_flange" parent="${name}_link" xyz="${flange_xyz}" rpy="${flange_rpy}"/>

    <transmission name="${name}_transmission">
      <type>transmission_interface/SimpleTransmission</type>
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <joint name="${name}" role="joint1">
        <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
        <mechanical_reduction>${gear_ratio}</mechanical_reduction>
        <offset>0</offset>
      </joint>
      <actuator name="${name}_motor" role="actuator1">
        <mechanicalReduction>${gear_ratio}</mechanicalReduction>
      </actuator>
    </transmission>
  </xacro:macro>
</robot>
