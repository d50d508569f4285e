# spatial_arm6 reconfigured: a seventh module (a small actuator) is added on top of j6, and j6 is
# mounted the other way round (its axis turned by 180 degrees about the previous link). Modules
# j1..j5 are exactly as in spatial_arm6, so their bounds and gains must not change.
name: spatial_arm7
description: spatial_arm6 with a seventh module added on top and j6 mounted the other way round
gravity: [0.0, 0.0, -9.81]
modules:
  - type: base_standard
  - type: act_large
    id: j1
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - type: act_large
    id: j2
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
  - type: act_medium
    id: j3
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  - type: act_medium
    id: j4
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
    overrides:
      rotor: {misalignment: 0.017453292519943295, misalignment_axis: [1.0, 0.0, 0.0]}
  - type: act_small
    id: j5
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}
  - type: act_small
    id: j6
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}
  - type: act_small
    id: j7
    mount: {xyz: [0.0, 0.0, 0.0], rpy: [1.5707963267948966, 0.0, 0.0]}
  - type: gripper
    id: tool
payload:
  mass: 0.5
  com: [0.04, 0.0, 0.0]
  inertia: {ixx: 0.0002, iyy: 0.0002, izz: 0.0002}
scenario:
  # The paper's gains are sized for its heavy rotors (M_i = 10-40 kg m^2); these modules have
  # M_i = 0.0015-0.048 kg m^2, so their gains are derived from a tracking target instead.
  gains: {preset: auto, target_error: 1.0e-3}
  trajectory: {type: cosine, amplitude: 1.0, omega: 1.0471975511965976}
  duration: 18.0
