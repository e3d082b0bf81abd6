# Peer benchmark for shaped seeds (issue 19 item 3): a vibrated bed of rice
# seeds as 9-sphere clumps, the SeedDEM side of
# scaling/peer/vibrated_bed_multisphere.liggghts (LIGGGHTS fix multisphere).
# scaling/peer/run_shape_peer_bench.py runs this file with --set overrides
# (box and lattice for N, the explicit time step, step counts, the
# ellipsoid variant); as written it is the N = 5000 clump scene and runs on
# its own:
#
#   seeddem run inputs/peer_clump_bed.yaml                  # 9-sphere clumps
#   seeddem run inputs/peer_clump_bed.yaml \
#     --set 'insertion.0.shape={type: ellipsoid, semi_axes: [0.00285, 0.00155, 0.00135], orientation: random}'
#
# Seed: rice, ellipsoid semi-axes 2.85 x 1.55 x 1.35 mm (docs/shapes.md),
#   V = 4/3 pi a b c = 24.980 mm^3, density 1400 kg/m^3 -> body mass
#   m = 3.4973e-5 kg and principal inertia (m/5)(b^2 + c^2, a^2 + c^2,
#   a^2 + b^2) = (2.9552e-11, 6.9560e-11, 7.3617e-11) kg m^2 for both shape
#   variants (SeedDEM never masses a clump from its spheres). Contacts: the
#   axial chain of k = 9 inscribed spheres (fill: chain, the default), radii
#   0.734 .. 1.447 mm, centres on body x within +-2.116 mm.
# Stiffness: softened E = 5 MPa, nu 0.25 (shared/peers/README.md). Rayleigh
#   step of the smallest sub-sphere (the chain's end sphere, r = bc/a =
#   0.7342 mm): T_R = 6.652e-5 s, dt = 0.2 T_R = 1.3304e-5 s. The driver
#   reads that dt from a preparation run of this file and passes it to every
#   run as an explicit timestep.dt (the ellipsoid too, whose own Rayleigh
#   step of its smallest semi-axis would be 1.84 x larger), so all three runs
#   integrate with the same number.
# Box: area for a bed 20 mm deep (~3.5 grain lengths; about 7 grain
#   thicknesses when the grains lie flat) at solid fraction 0.6, aspect 5:3
#   like the sphere peer (0.10 x 0.06 m): Lx = sqrt(5/3 N V / (0.6 x 0.020)),
#   Ly = 0.6 Lx; N = 5000: 0.13171 x 0.079025 m. Fixed side walls and a lid
#   at 0.145 m; the bottom (a rectangle at z = 0) vibrates
#   z(t) = A sin(2 pi f (t - 0.25 s)), f = 11 Hz, A = 4 mm, after 0.25 s of
#   settling.
# Insertion: simple cubic lattice of the bounding spheres (radius 2.85 mm),
#   pitch 6 mm, +-0.1 mm jitter, first centres 0.1 mm + 2.85 mm off walls and
#   plate, random orientations (seed 1): 22 x 13 sites per layer for
#   N = 5000, 18 layers (top one partial, random sites), up to z ~ 0.105 m.
scene:
  name: peer_clump_bed
  type: generic
  thermo_interval: 6.2543e-04  # s: the driver sets 47 steps (fz_every) exactly
  settled_at: 0.25             # s: settled_mean_height_m (driver: S dt)
  average_from: 0.25           # s: mean_* over the vibration window

simulation:
  duration: 0.5                # s: 0.25 s settling + 0.25 s vibration
  timestep:
    rayleigh_factor: 0.2       # of the smallest sub-sphere (the driver passes the explicit dt)
  gravity: [0, 0, -9.81]
  skin: 0.0007                 # m: ~0.5 x the largest sub-sphere radius; the same in LIGGGHTS
  domain:                      # the box plus 1 mm; the bottom travels to -4 mm
    min: [-0.066855, -0.0405125, -0.006]
    max: [0.066855, 0.0405125, 0.150]
  seed: 1

materials:
  - {name: seed, density: 1400, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: aluminium, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}

interactions:
  # Hertz-Mindlin with tangential history (the only model); no rolling friction
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42}
  - {materials: [seed, aluminium], friction: 0.32, restitution: 0.48}

contact:
  model: hertz_mindlin
  rolling: none

walls:
  - name: sides                # side faces and lid; the bottom is the moving rectangle
    type: box
    material: aluminium
    min: [-0.065855, -0.0395125, -0.005]
    max: [0.065855, 0.0395125, 0.145]
    faces: [xmin, xmax, ymin, ymax, top]
  - name: bottom
    type: rectangle
    material: aluminium
    center: [0, 0, 0]
    u: [1, 0, 0]
    w: [0, 1, 0]
    length_u: 0.13171
    length_w: 0.079025
    motion:
      # 11 Hz, 4 mm: peak acceleration (2 pi 11)^2 0.004 = 19.1 m/s^2 = 1.95 g
      sine: {direction: [0, 0, 1], amplitude: 0.004, frequency: 11, start: 0.25}

insertion:
  - material: seed
    count: 5000
    shape: {type: multisphere, semi_axes: [0.00285, 0.00155, 0.00135], spheres: 9, orientation: random}   # SHAPE
    method: lattice
    spacing: 0.006             # >= the bounding diameter 5.7 mm + 2 jitter
    jitter: 0.0001
    region:
      min: [-0.065755, -0.0394125, 0.0001]
      max: [0.065755, 0.0394125, 0.140]

output:
  snapshot_interval: 0         # first and last step only (the driver asks for the KE samples)
  compression: 0
  vtk: {enabled: false}
  checkpoint: {interval: 0}    # only at the end (the driver restarts from it)
