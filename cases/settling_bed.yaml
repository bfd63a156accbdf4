# A bed of PVC granulate (docs/reference_dissertation.md section 5) poured into a steel box and settled.
# Hertz-Mindlin with EPSD2 rolling resistance. The dissertation's dt = 5e-5 s is 63 % of the Rayleigh
# time of the 2.5 mm grains and above the stable step of a sticking contact's tangential mode
# (2.1e-5 s, `dembody check`; docs/theory.md, time-step estimates): a settled bed boils at 5e-5 s,
# so this case runs at 2e-5 s.
name: settling_bed
description: 4,000 PVC spheres of 2.5-6 mm poured into a 70 mm steel box and settled for 0.4 s
domain: {min: [0.0, 0.0, 0.0], max: [0.07, 0.07, 0.25]}
gravity: [0.0, 0.0, -9.81]
materials:
  pvc: {preset: pvc}
  steel: {preset: steel}
contact: {normal: hertz, rolling: epsd2}
particles:
  - material: pvc
    size: {distribution: uniform, min_diameter: 0.0025, max_diameter: 0.006}
    region: {type: box, min: [0.0, 0.0, 0.0], max: [0.07, 0.07, 0.2]}
    count: 4000
    seed: 1
walls:
  - {type: box, name: bin, material: steel, min: [0.0, 0.0, 0.0], max: [0.07, 0.07, 0.25], open_top: true}
time: {step: 2.0e-5, end: 0.4}
output: {interval: 0.02, vtk: true, checkpoint_interval: 0.1}
