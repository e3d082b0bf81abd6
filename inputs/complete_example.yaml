scene:
  name: example
  type: generic
  thermo_interval: 0.005
  settled_at: 0.2
  average_from: 0.25
simulation:
  duration: 0.4
  gravity: [0, 0, -9.81]
  domain: {min: [-0.051, -0.031, -0.006], max: [0.051, 0.031, 0.15]}
  seed: 2026
  skin: 0.0009
  timestep:
    rayleigh_factor: 0.2         # or dt: 2.0e-5 (not both)
    max_rayleigh_factor: 0.5
    force: false
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: aluminium, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}
interactions:
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42, rolling_friction: 0.01}
  - {materials: [seed, aluminium], friction: 0.32, restitution: 0.48}
contact:
  model: hertz_mindlin
  rolling: constant_directional_torque
walls:
  - name: sides
    type: box
    material: aluminium
    min: [-0.05, -0.03, -0.005]
    max: [0.05, 0.03, 0.145]
    faces: [xmin, xmax, ymin, ymax, top]
  - name: bottom
    type: rectangle
    material: aluminium
    center: [0, 0, 0]
    u: [1, 0, 0]
    w: [0, 1, 0]
    length_u: 0.1
    length_w: 0.06
    motion:
      sine: {direction: [0, 0, 1], amplitude: 0.004, frequency: 11, phase: 0, start: 0.2}
    regions:
      - {name: sensor_1, min: [0.01, 0.01, -0.001], max: [0.03, 0.025, 0.001]}
  - name: funnel
    type: mesh
    material: aluminium
    file: funnel.stl             # next to this YAML file (inputs/funnel.stl)
    scale: 0.001                 # STL in mm
    motion:
      rotation: {axis: [0, 0, 1], center: [0, 0, 0], angular_velocity: 2.0, start: 0}
insertion:
  - material: seed
    count: 1000                  # or mass: 0.025
    radius: 0.0018               # or {mean: 0.0018, std: 0.0001, min: 0.0016, max: 0.002}
    method: lattice
    spacing: 0.004
    jitter: 0.0001
    velocity: [0, 0, 0]
    region: {min: [-0.0498, -0.0298, 0.0002], max: [0.0498, 0.0298, 0.090]}  # below the funnel
