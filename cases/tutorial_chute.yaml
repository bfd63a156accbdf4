# The case of docs/tutorial.md: a heap of PVC granulate dropped onto a vibrating steel chute inclined
# at 25 deg; the grains slide down, leave the chute and are counted by a deletion region below it.
# Runs in well under a minute on two cores: `dembody run cases/tutorial_chute.yaml --out runs/chute`.
name: tutorial_chute
description: 600 PVC spheres of 5-6 mm on a 400 mm steel chute at 25 deg, vibrating at 25 Hz

# Everything happens inside this box [m]; particles leaving it are removed and counted as lost.
domain: {min: [-0.05, -0.06, -0.25], max: [0.55, 0.06, 0.25]}
gravity: [0.0, 0.0, -9.81]

materials:
  pvc: {preset: pvc}              # the dissertation's PVC granulate (docs/reference_dissertation.md section 5)
  steel:                          # explicit values, SI units
    density: 7850.0               # kg/m^3
    youngs_modulus: 2.1e11        # Pa
    poisson_ratio: 0.3
    restitution: 0.5
    friction: 0.5
    rolling_friction: 0.4
interactions:
  - {materials: [pvc, steel], friction: 0.377}   # measured wall friction of PVC on steel

contact: {normal: hertz, rolling: epsd2}

# A body carrying a triangle mesh: an open chute along the body's x axis, 80 mm wide with 30 mm side
# walls. The body is turned 25 deg about y (its x axis then points down-slope) and vibrates vertically.
bodies:
  - name: chute
    material: steel
    position: [0.0, 0.0, 0.12]
    axis: [0.0, 1.0, 0.0]
    angle: 25.0
    meshes:
      - {type: chute, width: 0.08, length: 0.4, wall_height: 0.03, offset: [0.2, 0.0, 0.0]}
    motion: {type: sinusoid, amplitude: [0.0, 0.0, 0.0005], frequency: 25.0}

# 600 grains packed at random (no overlaps) in a box above the upper end of the chute, released at t = 0.
particles:
  - material: pvc
    size: {distribution: uniform, min_diameter: 0.005, max_diameter: 0.006}
    region: {type: box, min: [0.01, -0.035, 0.13], max: [0.11, 0.035, 0.21]}
    count: 600
    seed: 3

# Grains that fall past the chute's lower end are removed here; their mass is counted.
deletion:
  - name: outlet
    region: {type: box, min: [-0.05, -0.06, -0.25], max: [0.55, 0.06, -0.15]}

time: {step: 4.0e-5, end: 0.8, max_impact_speed: 2.0}
output: {interval: 0.02, vtk: true}
