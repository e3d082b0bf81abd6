# Issue 20 item 1's base case: why is the simulated bed flatter than the
# paper's? Paper 000's tray at half size in each direction (350 x 210 mm,
# a quarter of the area) that keeps the full-size 60 mm sensors, at kappa_0
# = 1.2 g/cm2: rice as volume-equivalent spheres, the paper's materials
# except E softened to 5 MPa (the study varies it), 11 Hz, 4 mm, |gamma| <=
# 2.5 deg re-targeted every 0.5 s; 0.5 s settling + 10 s vibration. The
# study (scaling/tray_factors/run_factor_study.py) changes one factor at a
# time from this file with --set, over several interference seeds.
#
# The sensors' centres sit at half the paper's insets (60 / 47.5 mm from
# each corner), so they cover the same fraction of the bottom's corners.
scene:
  name: tray_half
  type: tray
  thermo_interval: 0.01

simulation:
  duration: 10.5           # s: 0.5 s settling + 10 s vibration (110 cycles)
  timestep:
    rayleigh_factor: 0.2
  gravity: [0, 0, -9.81]
  skin: 0.0009             # m (0.5 R)
  seed: 2019

materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: al7075, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}

interactions:
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42}
  - {materials: [seed, al7075], friction: 0.32, restitution: 0.48}

tray:
  length: 0.35             # m
  width: 0.21              # m
  wall_height: 0.08        # m
  material: al7075
  seed:
    material: seed
    semi_axes: [0.00285, 0.00155, 0.00135]   # m
  kappa0: 1.2
  settle_time: 0.5         # s
  vibration: {frequency: 11, amplitude: 0.004, ramp_cycles: 1, tilt_x_deg: 0, tilt_y_deg: 0}
  interference: {max_angle_deg: 2.5, interval: 0.5, seed: 1}
  sensors: {side: 0.06, inset_x: 0.06, inset_y: 0.0475, sample_rate: 1000}
  ground_truth: {areas_x: 10, areas_y: 6, interval: 0.01}
  pipeline: {cutoff: 1.0, noise_ratio: 0.025, kf_time_constant: 0.5, warmup: 1.0}

output:
  snapshot_interval: 0.5
  vtk: {enabled: false}
  checkpoint: {interval: 0.25, keep: 2}
