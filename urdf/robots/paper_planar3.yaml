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
