# A rotating drum (triangle mesh with four lifters) at 20 rpm tumbling 2,500 PVC spheres.
# The drum torque about its axis is written to bodies.csv (column ty: the axis is y).
# dt = 3.125e-5 s (640 steps per output frame), below the stable step of a sticking contact's
# tangential mode for the 4 mm grains (3.9e-5 s, `dembody check`); the dissertation's 5e-5 s is above it.
name: rotating_drum
description: drum 200 mm x 60 mm, 4 lifters of 15 mm, 20 rpm, 2,500 PVC spheres of 4-6 mm
domain: {min: [-0.12, -0.04, -0.12], max: [0.12, 0.04, 0.12]}
gravity: [0.0, 0.0, -9.81]
materials:
  pvc: {preset: pvc}
  steel: {preset: steel}
contact: {normal: hertz, rolling: epsd2}
bodies:
  - name: drum
    material: steel
    # The drum primitive turns about its z axis: tilt the body 90 deg about x so that it turns about y.
    axis: [1.0, 0.0, 0.0]
    angle: 90.0
    reference_point: [0.0, 0.0, 0.0]
    meshes:
      - {type: drum, radius: 0.1, length: 0.06, lifters: 4, lifter_height: 0.015, segments: 72}
    motion: {type: rotation, axis: [0.0, 1.0, 0.0], point: [0.0, 0.0, 0.0], rpm: 20.0, start: 0.3}
particles:
  - material: pvc
    size: {distribution: uniform, min_diameter: 0.004, max_diameter: 0.006}
    region: {type: box, min: [-0.06, -0.028, -0.06], max: [0.06, 0.028, 0.06]}
    count: 2500
    seed: 5
time: {step: 3.125e-5, end: 2.0}
output: {interval: 0.02, vtk: true, checkpoint_interval: 0.5}
