# mrr-toolkit module catalog: one datasheet per module type.
#
# Units (SI throughout): length [m], mass [kg], inertia [kg m^2] about the body's centre of mass,
# angles [rad], joint velocity [rad/s], joint effort [N m] (link side).
# Motor-side quantities (the paper's eq. 1-4 are written on the motor side): motor torque limit and
# friction parameters are torques at the rotor [N m]; friction is a function of the *joint*
# velocity, so b is [N m s/rad], f_tau [s^2/rad^2]. friction.spatial_frequency [1/rad] (optional,
# default 20): the true parameters vary with the joint's position no faster than this times their
# half-range, f_q no faster than this times rho_f; the certificate uses it to bound how fast
# friction changes, and the simulated friction varies with position up to it.
# Torque sensor: full_scale and noise (standard deviation) in [N m] at the link side; ripple and
# nonlinearity as fractions (0.05 = 5 %); delay [s]; resolution (quantisation step) [N m].
#
# Frames of a joint module (see urdf/modules/joint_module.urdf.xacro): the housing frame is the
# previous flange moved by the mounting given in the robot configuration; joint.axis is in that
# frame; link.com and flange are given in the joint (housing) frame at q = 0; rotor.xyz and
# rotor.axis are in the housing frame; rotor.misalignment tilts the actual rotor axis away from the
# designed one by that angle about misalignment_axis (both in the housing frame).

modules:
  # ---------------------------------------------------------------- the paper's robot (Table 1)
  # A 3-DOF planar arm in a horizontal plane. Link masses and inertias include the actuator's
  # (Table 1 note), so the rotors carry no mass of their own: only the axial inertia I_m that the
  # paper models, and a disc's transverse inertia I_m/2, which a planar motion never excites.
  paper_base:
    kind: base
    description: Fixed base of the paper's planar robot
    mass: 10.0
    com: [0.0, 0.0, -0.05]
    inertia: {ixx: 0.1, iyy: 0.1, izz: 0.1}
    geometry: {length: 0.1, radius: 0.15}
    flange: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}

  paper_joint_1:
    kind: joint
    description: Paper Table 1, module 1 (1 m link, 8 kg, rotor 0.4 kg m^2, gear 100)
    link:
      mass: 8.0
      com: [0.5, 0.0, 0.0]
      inertia: {ixx: 0.01, iyy: 1.0, izz: 1.0}
      geometry: {length: 1.0, radius: 0.04}
    flange: {xyz: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -3.14159, upper: 3.14159, velocity: 3.0, effort: 20000.0}
    rotor:
      inertia: 0.4
      inertia_transverse: 0.2
      mass: 0.0
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 100.0
    motor: {torque_limit: 200.0}
    friction: &paper_friction
      nominal: {b: 1.2, f_c: 3.0, f_s: 4.0, f_tau: 80.0}
      range:
        b: [1.2, 1.8]
        f_c: [2.8, 4.2]
        f_s: [4.0, 6.0]
        f_tau: [80.0, 120.0]
      rho_f: 0.5
    sensor: &paper_sensor
      full_scale: 200.0
      noise: 0.0
      ripple: 0.0
      nonlinearity: 0.0
      delay: 0.0
      resolution: 0.0

  paper_joint_2:
    kind: joint
    description: Paper Table 1, module 2 (1 m link, 5 kg, rotor 0.2 kg m^2, gear 100)
    link:
      mass: 5.0
      com: [0.5, 0.0, 0.0]
      inertia: {ixx: 0.01, iyy: 0.8, izz: 0.8}
      geometry: {length: 1.0, radius: 0.035}
    flange: {xyz: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -3.14159, upper: 3.14159, velocity: 3.0, effort: 20000.0}
    rotor:
      inertia: 0.2
      inertia_transverse: 0.1
      mass: 0.0
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 100.0
    motor: {torque_limit: 200.0}
    friction: *paper_friction
    sensor: *paper_sensor

  paper_joint_3:
    kind: joint
    description: Paper Table 1, module 3 (1 m link, 4 kg, rotor 0.1 kg m^2, gear 100)
    link:
      mass: 4.0
      com: [0.5, 0.0, 0.0]
      inertia: {ixx: 0.01, iyy: 0.6, izz: 0.6}
      geometry: {length: 1.0, radius: 0.03}
    flange: {xyz: [1.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -3.14159, upper: 3.14159, velocity: 3.0, effort: 20000.0}
    rotor:
      inertia: 0.1
      inertia_transverse: 0.05
      mass: 0.0
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 100.0
    motor: {torque_limit: 200.0}
    friction: *paper_friction
    sensor: *paper_sensor

  # ------------------------------------------------------- a family of actuators for spatial arms
  # Frameless motor + strain-wave gear + strain-gauge torque sensor, in three sizes. Each module's
  # output link is a tube along the joint frame's x axis ending in the output flange; the housing
  # (a cylinder about the joint axis) holds the rotor on the axis.
  base_standard:
    kind: base
    description: Floor or table base, 0.12 m high pedestal
    mass: 6.0
    com: [0.0, 0.0, 0.06]
    inertia: {ixx: 0.03, iyy: 0.03, izz: 0.03}
    geometry: {length: 0.12, radius: 0.1}
    flange: {xyz: [0.0, 0.0, 0.12], rpy: [0.0, 0.0, 0.0]}

  act_large:
    kind: joint
    description: Large actuator (shoulder), 160:1, 300 N m sensor
    link:
      mass: 3.2
      com: [0.16, 0.0, 0.0]
      inertia: {ixx: 0.006, iyy: 0.035, izz: 0.035}
      geometry: {length: 0.32, radius: 0.05}
    flange: {xyz: [0.32, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -2.8, upper: 2.8, velocity: 2.0, effort: 280.0}
    rotor:
      inertia: 3.0e-4
      inertia_transverse: 1.7e-4
      mass: 0.45
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 160.0
    motor: {torque_limit: 2.0}
    friction:
      nominal: {b: 0.020, f_c: 0.050, f_s: 0.030, f_tau: 150.0}
      range:
        b: [0.016, 0.026]
        f_c: [0.040, 0.065]
        f_s: [0.020, 0.040]
        f_tau: [120.0, 190.0]
      rho_f: 0.008
    sensor:
      full_scale: 300.0
      noise: 0.05
      ripple: 0.01
      nonlinearity: 0.002
      delay: 0.0005
      resolution: 0.01

  act_medium:
    kind: joint
    description: Medium actuator (elbow), 120:1, 120 N m sensor
    link:
      mass: 2.0
      com: [0.14, 0.0, 0.0]
      inertia: {ixx: 0.003, iyy: 0.018, izz: 0.018}
      geometry: {length: 0.28, radius: 0.04}
    flange: {xyz: [0.28, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -2.8, upper: 2.8, velocity: 2.5, effort: 110.0}
    rotor:
      inertia: 9.0e-5
      inertia_transverse: 5.0e-5
      mass: 0.2
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 120.0
    motor: {torque_limit: 1.0}
    friction:
      nominal: {b: 0.010, f_c: 0.025, f_s: 0.015, f_tau: 150.0}
      range:
        b: [0.008, 0.013]
        f_c: [0.020, 0.032]
        f_s: [0.010, 0.020]
        f_tau: [120.0, 190.0]
      rho_f: 0.004
    sensor:
      full_scale: 120.0
      noise: 0.02
      ripple: 0.01
      nonlinearity: 0.002
      delay: 0.0005
      resolution: 0.005

  act_small:
    kind: joint
    description: Small actuator (wrist), 100:1, 30 N m sensor
    link:
      mass: 0.9
      com: [0.06, 0.0, 0.0]
      inertia: {ixx: 0.0008, iyy: 0.0022, izz: 0.0022}
      geometry: {length: 0.12, radius: 0.03}
    flange: {xyz: [0.12, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
    joint: {axis: [0.0, 0.0, 1.0], lower: -3.0, upper: 3.0, velocity: 3.5, effort: 28.0}
    rotor:
      inertia: 1.5e-5
      inertia_transverse: 8.0e-6
      mass: 0.06
      xyz: [0.0, 0.0, 0.0]
      axis: [0.0, 0.0, 1.0]
      misalignment: 0.0
      misalignment_axis: [1.0, 0.0, 0.0]
    gear_ratio: 100.0
    motor: {torque_limit: 0.3}
    friction:
      nominal: {b: 0.004, f_c: 0.010, f_s: 0.006, f_tau: 150.0}
      range:
        b: [0.003, 0.005]
        f_c: [0.008, 0.013]
        f_s: [0.004, 0.008]
        f_tau: [120.0, 190.0]
      rho_f: 0.0015
    sensor:
      full_scale: 30.0
      noise: 0.005
      ripple: 0.01
      nonlinearity: 0.002
      delay: 0.0005
      resolution: 0.001

  # ------------------------------------------------------------------------- passive modules
  link_tube_300:
    kind: link
    description: Passive carbon tube, 0.3 m between flanges
    mass: 0.6
    com: [0.15, 0.0, 0.0]
    inertia: {ixx: 0.0004, iyy: 0.0047, izz: 0.0047}
    geometry: {length: 0.3, radius: 0.035}
    flange: {xyz: [0.3, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}

  elbow_90:
    kind: link
    description: Passive 90 degree elbow; the output flange faces the input's x axis
    mass: 0.4
    com: [0.04, 0.0, 0.0]
    inertia: {ixx: 0.0003, iyy: 0.0004, izz: 0.0004}
    geometry: {length: 0.08, radius: 0.035}
    flange: {xyz: [0.08, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}

  gripper:
    kind: tool
    description: Parallel gripper, 0.8 kg, tool centre point 0.12 m out
    mass: 0.8
    com: [0.05, 0.0, 0.0]
    inertia: {ixx: 0.0012, iyy: 0.0015, izz: 0.0015}
    geometry: {length: 0.12, radius: 0.04}
    flange: {xyz: [0.12, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
