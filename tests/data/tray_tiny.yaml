# The tiny tray of the tray tests (tests/mpi/test_tray_restart.cpp,
# tests/unit/test_tray_results.cpp): a 100 x 60 mm tray, ~340 seeds in one
# layer, landed after 20 ms, then vibrated at 100 Hz, 0.05 mm (2 g, as the
# paper's 11 Hz, 4 mm; three whole cycles for the cycle estimator) with an
# interference angle that changes every 10 ms; sensors sampled at 5 kHz
# (every 6 steps), ground truth every 2 ms. 0.052 s = 1800 steps.
# No `output:` section: each test appends or overrides its own.
scene: {name: tray_tiny, type: tray, thermo_interval: 0.002}
simulation: {duration: 0.052, skin: 0.0009, seed: 3}
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: al7075, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}
interactions:
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42}
  - {materials: [seed, al7075], friction: 0.32, restitution: 0.48}
tray:
  length: 0.1
  width: 0.06
  wall_height: 0.03
  material: al7075
  seed: {material: seed, semi_axes: [0.00285, 0.00155, 0.00135]}
  kappa0: 0.15
  settle_time: 0.02
  vibration: {frequency: 100, amplitude: 0.00005, ramp_cycles: 0.2}
  interference: {interval: 0.01, seed: 11}
  sensors: {side: 0.02, inset_x: 0.018, inset_y: 0.014, sample_rate: 5000}
  ground_truth: {interval: 0.002}
  pipeline: {warmup: 0.002, kf_time_constant: 0.005}
