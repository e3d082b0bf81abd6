# TEST SCENE (not a calibrated model): 500 rice-shaped rigid bodies poured
# into a 60 x 40 mm box and left to settle. It exercises the shaped-particle
# output (results.h5 orientations, the ParaView ellipsoids, restart of
# clumps; tests/e2e/restart_shapes.sh, tests/e2e/paraview.sh) and runs in
# seconds on two cores.
#
# Parameter sources:
#  - grain: triaxial ellipsoid with semi-axes 2.85 x 1.55 x 1.35 mm, the rice
#    grain used throughout docs/shapes.md and docs/contact.md, approximated
#    for contacts by an axial chain of k = 5 inscribed spheres (the
#    ellipsoid's mass and inertia are kept; docs/shapes.md has the errors);
#  - density 1400 kg/m^3: the worked rice example of docs/shapes.md (not
#    re-verified against a measurement);
#  - Young's modulus 5 MPa: deliberately softened (like inputs/demo.yaml) so
#    the Rayleigh step is large; real grains are orders of magnitude stiffer;
#  - Poisson ratio, friction and restitution: the demo's seed values
#    (inputs/demo.yaml), not rice measurements.
scene:
  name: rice_box
  type: generic
  thermo_interval: 0.005   # s between time-series samples

simulation:
  duration: 0.12           # s: the bodies fall ~6 cm and come to rest
  timestep:
    rayleigh_factor: 0.2   # of the smallest sub-sphere's Rayleigh step
  gravity: [0, 0, -9.81]
  skin: 0.0007             # m (~ the tip sub-sphere radius)
  domain:
    min: [-0.031, -0.021, -0.006]
    max: [0.031, 0.021, 0.1]
  seed: 2026

materials:
  - {name: rice, density: 1400, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: aluminium, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}

interactions:
  - {materials: [rice, rice], friction: 0.48, restitution: 0.42}
  - {materials: [rice, aluminium], friction: 0.32, restitution: 0.48}

walls:
  - name: box
    type: box
    material: aluminium
    min: [-0.03, -0.02, 0]
    max: [0.03, 0.02, 0.095]

insertion:
  - material: rice
    count: 500
    shape: {type: multisphere, semi_axes: [0.00285, 0.00155, 0.00135], spheres: 5}
    method: lattice
    spacing: 0.006         # > the 5.7 mm bounding diameter: bodies start apart
    jitter: 0.0001
    region:
      min: [-0.0295, -0.0195, 0.003]
      max: [0.0295, 0.0195, 0.09]

output:
  snapshot_interval: 0.02
  vtk: {interval: 0.02}
  checkpoint: {interval: 0.04, keep: 5}
