# The robot of the paper's section 4: three joint modules of Table 1 in series, every joint axis
# vertical, so the arm moves in a horizontal plane and gravity does no work.
name: paper_planar3
description: 3-DOF planar modular robot of Liu, Abdul and Goldenberg, section 4 and Table 1
gravity: [0.0, 0.0, -9.81]
modules:
  - type: paper_base
  - type: paper_joint_1
    id: j1
  - type: paper_joint_2
    id: j2
  - type: paper_joint_3
    id: j3
scenario:
  # Section 4: the gains of eq. (38), q_d = 1 - cos(pi t / 3) on every joint for 18 s, the
  # friction b = 1.5 + 0.3 sin(10 q), ..., f_q = 0.5 sin(3 q) (built from the datasheet ranges),
  # ideal torque sensors, a 1 kHz controller.
  duration: 18.0
  rate: 1000.0
  gains: {preset: paper}
  trajectory: {type: cosine, amplitude: 1.0, omega: 1.0471975511965976, offset: 0.0}
  friction: {law: datasheet, range_scale: 1.0, freq: 10.0, fq_freq: 3.0}
