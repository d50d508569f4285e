# c14209 of the exploration: paper_joint_2/paper_joint_2/paper_joint_1
name: planar_10kg_c14209
description: candidate of the exploration planar_10kg
gravity:
- 0.0
- 0.0
- -9.81
modules:
- type: paper_base
- type: paper_joint_2
  id: j1
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 0.0
    - 0.0
  overrides:
    gear_ratio: 240
    sensor:
      full_scale: 1000
- type: paper_joint_2
  id: j2
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 0.0
    - 0.0
  overrides:
    gear_ratio: 240
    sensor:
      full_scale: 1000
- type: paper_joint_1
  id: j3
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 0.0
    - 0.0
  overrides:
    gear_ratio: 160
    sensor:
      full_scale: 1000
payload:
  mass: 10.0
  com:
  - 0.05
  - 0.0
  - 0.0
  inertia:
    ixx: 0.02
    iyy: 0.02
    izz: 0.02
scenario:
  gains:
    preset: auto
    target_error: 0.0002
  trajectory:
    type: cosine
    amplitude: 1.0
    omega: 1.0471975511965976
  duration: 6.0
  rate: 1000.0
  substeps: 2
  seed: 503638226
