# Double-row pneumatic metering plate of paper 001 (Li et al. 2021,
# Sustainability 13, 1374) at the paper's centre point: NP = 1.5 kPa,
# AV = 2.5 rad/s, CA = 60 deg (Table 2, level 0), 180 spacings per row
# (section 2.5). Scene type `metering`: every key in docs/input.md.
# Full stiffness and the whole seed box: hours on 2 cores; see
# metering_demo.yaml for a few-minute version.
scene:
  name: metering_base
  type: metering
  thermo_interval: 0.01

simulation:
  # duration and domain are derived by the scene when left out:
  # start_time + vacuum sweep / AV + (spacings + 2) hole pitches / AV.
  timestep:
    rayleigh_factor: 0.2
  gravity: [0, 0, -9.81]
  seed: 2021

materials:
  # Brassica chinensis seed. Density from the paper's own numbers: 1000-seed
  # mass 2.410 g (Table 1) over the mean sphere volume of the equivalent
  # diameter distribution below (pi/6 (mu^3 + 3 mu sigma^2) = 2.469 mm^3):
  # 976 kg/m^3.
  # Poisson 0.25 and shear modulus 1.1e7 Pa (E = 2 G (1 + nu) = 2.75e7 Pa)
  # are the values commonly used for rapeseed (Brassica napus, the closest
  # seed with published DEM data) in EDEM studies of rapeseed metering
  # devices, e.g. the calibration of Cao et al. 2021, Processes 9(4) 605
  # (doi:10.3390/pr9040605) and the Liao Qingxi group's rapeseed meters
  # (Elebaid et al. 2018, paper 001 ref. [10]). (Not re-verified against the
  # original tables here: check before quoting.)
  - {name: seed, density: 976, youngs_modulus: 2.75e7, poisson: 0.25}
  # Metering plate, box and scrapers: aluminium alloy (E 69 GPa, nu 0.33,
  # 2700 kg/m^3, handbook values).
  - {name: aluminium, density: 2700, youngs_modulus: 6.9e10, poisson: 0.33}

interactions:
  # Rapeseed-rapeseed: restitution 0.6, static friction 0.5, rolling 0.01;
  # rapeseed-aluminium: restitution 0.6, static friction 0.3, rolling 0.01
  # (ranges of the rapeseed calibrations cited above; the static friction
  # angle 18.95 deg of paper 001 section 2.3.2 against the tube resin gives
  # mu = 0.34, consistent with the 0.3 used for the plate).
  - {materials: [seed, seed], friction: 0.5, restitution: 0.6, rolling_friction: 0.01}
  - {materials: [seed, aluminium], friction: 0.3, restitution: 0.6, rolling_friction: 0.01}

contact:
  model: hertz_mindlin
  # R* lever, relative spin (EDEM RVD = LIGGGHTS cdt): the model every result
  # of this scene so far ran with (before session 10 it was called
  # constant_directional_torque); EDEM standard: docs/contact.md
  rolling: relative_velocity_dependent

metering:
  plate:
    diameter: 0.200          # m, D (paper 001 section 2.3.1)
    material: aluminium
    angular_velocity: 2.5    # rad/s, AV
    start_time: 0.25         # s: the box settles first, then rotation and vacuum start
  rows:
    # R2 = 75 mm, d2 = 1.1 mm; R1 = R2 - l_AD = 67 mm, d1 = 1.0 mm; N = 60.
    # Per-row calibration (session 6, docs/metering.md "Per-row calibration"):
    # with one set of suction parameters the inner row was too good (QI 95-100 %
    # against the paper's 94.58 % maximum at 1.63 kPa, section 3.1). The rows'
    # own values stand for what differs between them in the device and is not
    # modelled (the bed over each row, the stirring wheel, each row's cleaning
    # device). Outer: leak_fraction 0.17 (0.2 doubled too often above 2 kPa).
    # Inner: its cleaning device set closer (gate half-width 0.92 mm: it knocks
    # the largest seeds off, 0.85 mm gave MI 39.7 %, 0.96 mm 0 %) and a stronger
    # leak pull (0.3) for the doubles. Its capture_gap_factor 0.6830 (0.683 mm
    # on its 1.0 mm hole) is range_factor 0.5's end at CA 60, as the outer's;
    # its leak_gap_factor 1.8660 (1.866 mm) is leak_range_factor 2.0's.
    # CAUTION: these values were calibrated on the demo's softened seeds (E
    # 2.75e6). At this file's E = 2.75e7 the inner gate knocks off many more
    # seeds (44 of 60 holes filled against 59, docs/metering.md "What the
    # scene skips"): recalibrate before trusting this file's inner row.
    - {name: outer, radius: 0.075, hole_diameter: 1.1e-3, holes: 60, scraper_angle_deg: 56,
       suction: {leak_fraction: 0.17}}   # 56 (was 50): above the x_max wall top
    - {name: inner, radius: 0.067, hole_diameter: 1.0e-3, holes: 60, phase_deg: 3, scraper_angle_deg: 58,
       scraper_clearance: 0.92e-3, suction: {leak_fraction: 0.3, capture_gap_factor: 0.6830, leak_gap_factor: 1.8660}}
  cone_angle_deg: 60             # deg, CA
  cone_depth: 0.5e-3         # m, countersink depth h_c (assumed)
  vacuum:
    negative_pressure: 1500  # Pa, NP
    start_angle_deg: -35         # deg from the bottom, in the direction of rotation
    cutoff_angle_deg: 100        # deg
  suction:
    efficiency: 1.0          # NP is taken as the pressure under the seed (no loss)
    # Free parameters, calibrated against paper 001's single-factor results
    # only (Figures 7-9 text; Table 3 kept for validation), docs/metering.md.
    # Capture range beyond the seat, x mouth radius: short, because the drag of
    # the sink flow on a seed that does not cover the mouth is < its weight
    # (docs/metering.md). As range_factor x mouth radius: 2.0 (first model) MI 0 %
    # at NP 0.5 kPa; 0.25: MI 77 / 27 % (OC / IC); 0.5: MI 10.7 / 19.2 % (paper:
    # M >= 7 %). Since session 7 the capture's end is set by the throat, not by
    # the cone (assumption 3b): capture_gap_factor x hole diameter, the gap
    # where range_factor 0.5 put it at CA 60 (0.708 mm on the outer 1.1 mm hole;
    # the inner row's value is in its line). With range_factor the end moved
    # with CA and made the whole of the outer row's CA effect (CA 45: MI 14.3 %
    # against the paper's 2.8 %; 6.4 % with the throat-set end, docs/metering.md).
    capture_gap_factor: 0.6436
    # Range of the leak pull on second seeds of a sealed hole (doubles): the
    # first model's 2.0 x mouth radius, which reaches a seed touching the
    # sealing one (gap 1.03 mm). Since session 7 its end is throat-set as the
    # capture's (assumption 4b): leak_gap_factor x hole diameter, where 2.0 x
    # r_m put it at CA 60 (1.966 mm on the outer hole; inner: its line). With
    # the mouth-set range the 8 CCD corners missed Table 3 by QI 5.7 / 6.6, MI
    # 4.0 / 3.8 points (OC / IC) and 27 of 36 ANOVA terms agreed in
    # significance; with this one 6.6 / 4.9, 3.5 / 3.2 and 30 of 36
    # (docs/metering.md, sixth pass).
    leak_gap_factor: 1.7873
    # Strength k of that pull at r_m = r_throat. Calibrated (issue 7, session 4)
    # on the single-factor text of paper 001 (Figure 7: QI falls above ~1.7
    # kPa from multiples; Q >= 92 % up to 2.16 kPa), docs/metering.md:
    # 0.1 made no multiples (0 of 642 spacings), 0.4 made 50 / 27 % (OC / IC)
    # at 2.5 kPa, 0.2 makes 13.3 / 5.0 % at 2.5 kPa (60 spacings, no refill;
    # 16.7 / 1.7 % with the refill) and 1.7 / 1.7 % at 1.5 kPa: OC QI peaks
    # within 1.5-2.0 kPa; IC shows no peak. Table 3 not used (validation).
    leak_fraction: 0.2
  scraper: {clearance: 1.2e-3, length: 6.0e-3, height: 4.0e-3}
  seed_box:
    # Issue 7 (see metering_demo.yaml): corners inside the plate
    # (hypot(0.0625, 0.078) = 99.95 mm; the old x_max 0.065, floor -0.088 left
    # a gap at 109 mm), x_max wall top (0.0625, -0.0435) 76.2 mm from the
    # centre, just below both rows' exit, and 5100 seeds settling to ~ -61.6
    # mm (solid fraction 0.6), above the inner row's lowest point (-67 mm).
    x_min: -0.045
    x_max: 0.0625
    depth: 0.012
    floor: -0.078
    height: 0.0345
    agitator: {amplitude: 0.5e-3, frequency: 12}   # stands in for the stirring wheel
    # Keep the box stocked (src/scenes/seed_refill.hpp): released and spilled
    # seeds are put back above the box instead of leaving the DEM. Without it
    # the demo lost 14 % of its seeds in a 60-spacing run at NP 2.5 kPa (423 of
    # 3100 in 3.8 s, 263 of them spilled), the paper's box is kept full.
    refill: true
  seeds:
    material: seed
    count: 5100
    # Equivalent diameter (paper 001 eq. 1) from Table 1: mean
    # (1.74 x 1.65 x 1.63)^(1/3) = 1.673 mm; min (1.39 x 1.30 x 1.33)^(1/3) =
    # 1.338 mm; max (2.04 x 1.91 x 1.97)^(1/3) = 1.972 mm; std by propagating
    # the three axes' spreads (0.15, 0.13, 0.16 mm) as independent:
    # De/3 sqrt(sum (s_i/m_i)^2) = 0.085 mm.
    diameter: {mean: 1.673e-3, std: 0.085e-3, min: 1.338e-3, max: 1.972e-3}
  belt:
    spacing: 0.045           # m, theoretical spacing L (section 2.5)
  drop:
    inlet_height: -0.02      # m: tube inlet below the cut-off point
    tube_length: 0.15
    tube_angle_deg: 60           # deg, beta (section 2.3.2)
    tube_friction: 0.343     # tan(18.95 deg)
    outlet_height: 0.03      # m above the belt
    # Scatter of the release and the tube transit (src/scenes/seed_transit.hpp,
    # docs/metering.md "Spacing scatter"): seeded per seed, reproducible on any
    # rank count. Assumptions, not measured for this seed and tube: the release
    # angle scatters by ~ the angle a 1.1 mm hole takes to cross the edge of the
    # vacuum seal (0.84 deg on R 75 mm: std 0.5 deg), the time in the tube by 3 %
    # (bounces on the wall). Zhao et al. 2010 (Biosystems Eng. 106:344) found
    # release-angle variation a main cause of spacing non-uniformity for
    # rapeseed. Together: a precision (CV of the qualified spacings) of 18-19 %
    # in the demo, inside the 10-25 % of vacuum-seeder tests; paper 001 does not
    # report its spacing CV. 0 and 0: the deterministic drop.
    release_angle_std_deg: 0.5   # deg
    tube_time_cv: 0.03
    scatter_seed: 2021
  measurement:
    spacings: 180
