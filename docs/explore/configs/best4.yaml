# c79589 of the exploration: act_large/act_large/act_medium/act_medium/act_medium
name: arm5_2kg_c79589
description: candidate of the exploration arm5_2kg
gravity:
- 0.0
- 0.0
- -9.81
modules:
- type: base_standard
- type: act_large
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
    gear_ratio: 160
- type: act_large
  id: j2
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 1.5707963267948966
    - 0.0
    - 0.0
  overrides:
    gear_ratio: 160
- type: act_medium
  id: j3
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 1.5707963267948966
    - 0.0
  overrides:
    gear_ratio: 160
- type: act_medium
  id: j4
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 1.5707963267948966
    - 0.0
  overrides:
    gear_ratio: 160
- type: act_medium
  id: j5
  mount:
    xyz:
    - 0.0
    - 0.0
    - 0.0
    rpy:
    - 0.0
    - 1.5707963267948966
    - 0.0
  overrides:
    gear_ratio: 160
- type: gripper
  id: tool
payload:
  mass: 2.0
  com:
  - 0.05
  - 0.0
  - 0.0
  inertia:
    ixx: 0.002
    iyy: 0.002
    izz: 0.002
scenario:
  gains:
    preset: auto
    target_error: 0.001
  trajectory:
    type: cosine
    amplitude: 1.0
    omega: 1.0471975511965976
  duration: 6.0
  rate: 1000.0
  substeps: 2
  seed: 772774268
