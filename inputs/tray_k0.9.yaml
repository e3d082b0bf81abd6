# Paper 000 at full scale: the 700 x 420 mm vibrating tray loaded to
# kappa_0 = 0.9 g/cm2 (one of the paper's three loadings), rice seeds as
# spheres of the seed's volume (semi-axes 2.85, 1.55, 1.35 mm -> r = 1.8135
# mm, 27.0 mg; the paper's ellipsoid weighs 26.5 mg), the paper's materials
# (E = 375 MPa), f = 11 Hz, A = 4 mm, |gamma| <= 2.5 deg, sensors and
# ground-truth areas as the paper. A cluster job:
#   mpirun -np N seeddem run inputs/tray_k0.9.yaml
# then, with the three loadings done, the paper's pooled corrections:
#   seeddem analyze out/tray_k0.9 out/tray_k1.2 out/tray_k1.5
#
# seeddem check inputs/tray_k0.9.yaml:
#   particles 98077, total mass 2.648 kg, lattice 175 x 105 x 6, spacing 3.99 mm
#   Rayleigh time step 1.66637e-05 s, time step 3.33275e-06 s (0.2 x Rayleigh)
#   steps 3150552 (10.5 s), sensor sampling 1000.18 Hz (every 300 steps),
#   estimated memory 57.2 MiB total
#
# Expected cost, measured on this machine (AMD EPYC, session 4): the full
# tray at kappa_0 = 1.2 (130770 seeds, E softened to 5 MPa, 3.0 s) ran on
# 1 rank at 8.0e6 particle-steps per CPU-second (1.36e10 particle-steps in
# 1700 CPU-s, sharing the machine; the cost per particle-step depends little
# on E). At E = 375 MPa one simulated second is 3.0e5 steps x 98077 seeds
# = 2.9e+10 particle-steps = ~1.0 core-hours; the whole 10.5 s ~11
# core-hours, i.e. ~10 min on 64 cores if the slab decomposition scaled
# ideally (slabs along X must be >= 3.6 mm thick: at most 190 ranks for 700
# mm; expect less than linear near that).
scene:
  name: tray_k0.9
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
  # rice seed Changyou #5 (paper 000 section 2)
  - {name: seed, density: 1080, youngs_modulus: 3.75e8, poisson: 0.25}
  # aluminium alloy 7075 (density, E, nu: handbook values; the paper names the alloy only)
  - {name: al7075, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}

interactions:
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42}
  - {materials: [seed, al7075], friction: 0.32, restitution: 0.48}

tray:
  length: 0.7              # m
  width: 0.42              # m
  wall_height: 0.08        # m: lattice fill <= 36 mm, settled layer <= 25 mm
  material: al7075
  seed:
    material: seed
    semi_axes: [0.00285, 0.00155, 0.00135]   # m
  kappa0: 0.9
  settle_time: 0.5         # s
  vibration: {frequency: 11, amplitude: 0.004, ramp_cycles: 1, tilt_x_deg: 0, tilt_y_deg: 0}
  interference: {max_angle_deg: 2.5, interval: 0.5, seed: 5}
  sensors: {side: 0.06, inset_x: 0.12, inset_y: 0.095, sample_rate: 1000}
  ground_truth: {areas_x: 10, areas_y: 6, interval: 0.01}
  pipeline: {cutoff: 1.0, noise_ratio: 0.025, kf_time_constant: 0.5, warmup: 1.0}
