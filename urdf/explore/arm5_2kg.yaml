# Which 5-joint arm to build from the spatial actuator family for a 2 kg payload at 1 mrad?
#
# Every slot takes one of the three actuator sizes (act_large, act_medium, act_small) with one of
# two gear options (the catalog's 100:1 and 160:1 strain-wave gears); slots 2-5 choose among
# mountings on the previous flange that make neighbouring axes parallel or perpendicular. The
# task: every joint follows the paper's 1 - cos(pi t / 3) reference (1 rad, one period in 6 s)
# with a 2 kg payload in the gripper, with auto gains designed for a 1 mrad bound at 1 kHz.
# 419904 candidates: sampled (10^4, seed 1), structure by structure with all 32 gear variants.
name: arm5_2kg
description: 5-joint arm of large, medium and small actuators, two gear options, 2 kg payload, 1 mrad
base: base_standard
tool: gripper
slots:
  - types: [act_large, act_medium, act_small]
    overrides: [{gear_ratio: 100}, {gear_ratio: 160}]
  - types: [act_large, act_medium, act_small]
    mounts: [{rpy: [1.5707963267948966, 0, 0]}, {rpy: [-1.5707963267948966, 0, 0]}]
    overrides: [{gear_ratio: 100}, {gear_ratio: 160}]
  - types: [act_large, act_medium, act_small]
    mounts: [{rpy: [0, 0, 0]}, {rpy: [1.5707963267948966, 0, 0]}, {rpy: [0, 1.5707963267948966, 0]}]
    overrides: [{gear_ratio: 100}, {gear_ratio: 160}]
  - types: [act_large, act_medium, act_small]
    mounts: [{rpy: [0, 0, 0]}, {rpy: [1.5707963267948966, 0, 0]}, {rpy: [0, 1.5707963267948966, 0]}]
    overrides: [{gear_ratio: 100}, {gear_ratio: 160}]
  - types: [act_large, act_medium, act_small]
    mounts: [{rpy: [0, 0, 0]}, {rpy: [1.5707963267948966, 0, 0]}, {rpy: [0, 1.5707963267948966, 0]}]
    overrides: [{gear_ratio: 100}, {gear_ratio: 160}]
payload: {mass: 2.0, com: [0.05, 0.0, 0.0], inertia: {ixx: 0.002, iyy: 0.002, izz: 0.002}}
task:
  target_error: 1.0e-3
  rate: 1000
  duration: 6.0
  trajectory: {type: cosine, amplitude: 1.0, omega: 1.0471975511965976}
constraints: {max_mass: 20.0, min_reach: 0.5, min_sensor_margin: 0.1}
search: {method: auto, samples: 10000, seed: 1}
verify: {certify: 5, best: 5, samples: 4}
