# A flat-bottomed PVC hopper with a 20 mm slot: filled, settled behind a shutter that slides away at
# t = 0.3 s, then discharging into a deletion region that counts the mass leaving.
# dt = 2.5e-5 s, below the stable step of a sticking contact's tangential mode for the 3 mm grains on
# steel (2.53e-5 s, `dembody check`); the dissertation's 5e-5 s is above it.
name: hopper_discharge
description: 3,000 PVC spheres of 3-5 mm discharge through a 20 mm x 30 mm slot
domain: {min: [-0.06, -0.005, 0.0], max: [0.16, 0.035, 0.26]}
gravity: [0.0, 0.0, -9.81]
materials:
  pvc: {preset: pvc}
  steel: {preset: steel}
contact: {normal: hertz, rolling: epsd2}
particles:
  - material: pvc
    size: {distribution: uniform, min_diameter: 0.003, max_diameter: 0.005}
    region: {type: box, min: [0.0, 0.0, 0.05], max: [0.1, 0.03, 0.25]}
    count: 3000
    seed: 7
walls:
  - {type: plane, name: left, material: steel, point: [0.0, 0.0, 0.0], normal: [1.0, 0.0, 0.0]}
  - {type: plane, name: right, material: steel, point: [0.1, 0.0, 0.0], normal: [-1.0, 0.0, 0.0]}
  - {type: plane, name: front, material: steel, point: [0.0, 0.0, 0.0], normal: [0.0, 1.0, 0.0]}
  - {type: plane, name: back, material: steel, point: [0.0, 0.03, 0.0], normal: [0.0, -1.0, 0.0]}
  - {type: rectangle, name: floor_left, material: steel, center: [0.02, 0.015, 0.05], normal: [0.0, 0.0, 1.0],
     u_axis: [1.0, 0.0, 0.0], size_u: 0.04, size_v: 0.03}
  - {type: rectangle, name: floor_right, material: steel, center: [0.08, 0.015, 0.05], normal: [0.0, 0.0, 1.0],
     u_axis: [1.0, 0.0, 0.0], size_u: 0.04, size_v: 0.03}
  - {type: rectangle, name: shutter, material: steel, center: [0.05, 0.015, 0.0495], normal: [0.0, 0.0, 1.0],
     u_axis: [1.0, 0.0, 0.0], size_u: 0.024, size_v: 0.03,
     motion: {velocity: [0.5, 0.0, 0.0], start: 0.3, end: 0.4}}
deletion:
  - name: outlet
    region: {type: box, min: [-0.06, -0.005, 0.0], max: [0.16, 0.035, 0.02]}
time: {step: 2.5e-5, end: 1.0}
output: {interval: 0.02, vtk: true, checkpoint_interval: 0.25}
