# Which 3- or 4-joint planar arm to build from the paper's modules, with which gears, to carry a
# 10 kg payload at 0.2 mrad?
#
# The paper's module family (urdf/catalog.yaml: paper_joint_1, _2, _3, Table 1: 1 m links of 8,
# 5 and 4 kg with rotors of 0.4, 0.2 and 0.1 kg m^2) on the paper's base, every joint axis
# vertical as in urdf/robots/paper_planar3.yaml (gravity does no work on the arm). Every slot
# takes one of the three modules with one of four gear ratios (120, 160, 200 or 240:1; the
# rotor is the module's own) and a 1 kN m torque sensor (the catalog's 200 N m one cannot
# carry 10 kg at the end of 3 m of links); the fourth slot may stay empty. The task: every
# joint follows the paper's 1 - cos(pi t / 3) reference (1 rad, one period in 6 s) with 10 kg
# in the last flange, auto gains designed for a 0.2 mrad bound at 1 kHz; at most 28 kg of
# modules, every sensor at most 90 % loaded.
# 22464 candidates: sampled (10^4, seed 1), structure by structure with all 64 or 256 gear
# variants.
name: planar_10kg
description: 3-4 joint planar arm of the paper's modules, four gear options, 10 kg payload, 0.2 mrad
base: paper_base
slots:
  - types: &modules [paper_joint_1, paper_joint_2, paper_joint_3]
    overrides: &gears
      - {gear_ratio: 120, sensor: {full_scale: 1000}}
      - {gear_ratio: 160, sensor: {full_scale: 1000}}
      - {gear_ratio: 200, sensor: {full_scale: 1000}}
      - {gear_ratio: 240, sensor: {full_scale: 1000}}
  - types: *modules
    overrides: *gears
  - types: *modules
    overrides: *gears
  - types: *modules
    overrides: *gears
    optional: true
payload: {mass: 10.0, com: [0.05, 0.0, 0.0], inertia: {ixx: 0.02, iyy: 0.02, izz: 0.02}}
task:
  target_error: 2.0e-4
  rate: 1000
  duration: 6.0
  trajectory: {type: cosine, amplitude: 1.0, omega: 1.0471975511965976}
constraints: {max_mass: 28.0, min_sensor_margin: 0.1}
search: {method: auto, samples: 10000, seed: 1}
verify: {certify: 10, best: 5, samples: 4}
