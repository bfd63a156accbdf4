# A bed of PVC granulate (REFERENCE.md section 5) poured into a steel box and settled.
# Hertz-Mindlin with EPSD2 rolling resistance at the dissertation's dt = 5e-5 s.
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
time: {step: 5.0e-5, end: 0.4}
output: {interval: 0.02, vtk: true, checkpoint_interval: 0.1}
