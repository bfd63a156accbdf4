# Pendulum impact (section 4.4.2 of the dissertation, docs/reference_dissertation.md section 4): a 1 m MBS pendulum
# released from horizontal carries a DEM steel sphere (r = 0.125 m, 64.22 kg) into a resting sphere
# of equal mass; no damping, no friction. m g L = 630.1 J passes to the struck sphere (4.43 m/s).
# The struck sphere sits 22.5 mm closer than touching at the bottom (half the Hertz maximum overlap),
# so that the contact is centred on the lowest point. `dembody verify pendulum-impact` runs the same
# with the FMU machines and checks the numbers.
# dt = 5e-5 s is the dissertation's choice (section 4.4.2); for 0.25 m spheres with a 1e7 Pa modulus it
# is far below every time-step estimate (`dembody check`: about 800 steps per contact).
name: pendulum_impact
domain: {min: [-3.0, -3.0, -1.0], max: [3.0, 3.0, 1.0]}
gravity: [0.0, 0.0, 0.0]          # the pendulum's gravity is in the machine; the struck sphere floats
materials:
  steel: {density: 7850.0, poisson_ratio: 0.3, youngs_modulus: 1.0e7, restitution: 1.0, friction: 0.0,
          rolling_friction: 0.0}
contact: {normal: hertz, rolling: none}
bodies:
  - name: bob
    material: steel
    position: [1.0, 0.0, 0.0]
    spheres: [{offset: [0.0, 0.0, 0.0], diameter: 0.25}]
spheres:
  - {material: steel, position: [-0.2275, -1.0, 0.0], diameter: 0.25}
machine:
  type: pendulum
  body: bob
  length: 1.0
  mass: 64.2236              # the bob sphere's mass, 7850 kg/m^3 x 4/3 pi (0.125 m)^3
  gravity: 9.81
  phi0: 1.5707963267948966   # horizontal, bob at (1, 0, 0) m
  pivot: [0.0, 0.0, 0.0]
  axis: [0.0, 0.0, 1.0]
  down: [0.0, -1.0, 0.0]
  integrator: {method: rk4, step: 1.0e-5}
coupling: {every: 1}
time: {step: 5.0e-5, end: 0.7}
output: {interval: 0.01, vtk: true}
