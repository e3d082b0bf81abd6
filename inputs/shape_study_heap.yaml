# Shape study (issue 6 item 6, "run time against error"), scene 2: angle of repose.
# 400 rice seeds in a 30 x 30 mm column (16 lattice layers, up to ~100 mm)
# are released at t = 0 and fall onto a finite 50 x 50 mm square plate with
# no side walls; seeds that roll off fall out of simulation.domain and are
# removed (lost_particles). The heap settles until the end (0.6 s). The angle
# of repose is measured from the final snapshot by scaling/shapes/run_shape_study.py
# (max centre height per 2 mm radial bin vs r, linear fit over 5 <= r <= 20 mm).
# This file is the REFERENCE variant (true ellipsoid); run_shape_study.py
# replaces the line marked "# SHAPE" for the other variants. Seed, materials,
# interactions and time-step rule as in inputs/shape_study_bed.yaml (see there).
#
# Capacity check: a cone on the 25 mm inscribed radius at 30-40 deg, bulk
# packing ~0.6, holds ~230-330 seeds; 400 overfill the plate so the heap
# reaches its edge and the excess falls off (a fixed-base heap).
scene:
  name: shape_study_heap
  type: generic
  thermo_interval: 0.005   # s
  average_from: 0.5        # s: mean_* metrics over the last 0.1 s

simulation:
  duration: 0.6            # s: fall of the column top ~0.14 s, then spreading and settling
  timestep:
    rayleigh_factor: 0.2   # dt = 0.2 x Rayleigh step of the smallest (sub-)sphere / semi-axis
  gravity: [0, 0, -9.81]
  skin: 0.0009             # m: same for all variants
  domain:                  # plate +- 25 mm, 20 mm margin; seeds 10 mm below the plate are removed
    min: [-0.045, -0.045, -0.010]
    max: [0.045, 0.045, 0.110]
  seed: 1                  # run_shape_study.py sets 1 and 2

materials:
  - {name: seed, density: 1400, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: aluminium, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}

interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.5, rolling_friction: 0.05}
  - {materials: [seed, aluminium], friction: 0.5, restitution: 0.5, rolling_friction: 0.05}

contact:
  model: hertz_mindlin
  rolling: constant_directional_torque

walls:
  - name: plate            # finite 50 x 50 mm square base at z = 0, no side walls
    type: rectangle
    material: aluminium
    center: [0, 0, 0]
    u: [1, 0, 0]
    w: [0, 1, 0]
    length_u: 0.050
    length_w: 0.050

insertion:
  - material: seed
    # 400 seeds: mass target 399.5 x 3.4973e-5 kg (same count for every variant)
    mass: 0.013972
    shape: {type: ellipsoid, semi_axes: [0.00285, 0.00155, 0.00135], orientation: random}   # SHAPE
    method: lattice
    # 6 mm pitch; 5 x 5 sites per layer for the bounding radius 2.85 mm and
    # for r_eq alike; 16 layers
    spacing: 0.006
    jitter: 0.0001
    region:
      min: [-0.015, -0.015, 0.003]
      max: [0.015, 0.015, 0.100]

output:
  snapshot_interval: 0.1   # s
  vtk: {enabled: false}
  checkpoint: {interval: 0}
