#pragma once
// The paper's linear force-to-SMA relation (paper 000 section 2), its own
// module so that the tray pipeline (tray_prediction) and the cycle
// estimator both use it without including each other.

namespace seeddem::analysis::tray {

inline constexpr double kStandardGravity = 9.80665;  // m/s2

// Linear force-to-SMA relation: kappa = F / (g cos(theta) S), in g/cm2 for F
// in N and S in cm2 (factor 1000 g/kg). The filtered normal force is the
// weight of the seed column above the area because the tray's acceleration,
// a(t) = -A w^2 sin(w t) along n_v, averages to zero over a vibration cycle:
// the impulse the bottom gives the column per cycle equals its weight times
// the period, whatever the impacts look like within the cycle. The 1 Hz
// low-pass keeps that mean and removes the 11 Hz impacts (-41.7 dB). theta is
// the tilt of the tray bottom (0 for the flat tray; the normal force then
// carries m g cos(theta)). What it neglects: wall and inter-column friction
// carrying part of the weight (Janssen), and net seed flow into or out of the
// area, which the filter sees as a change of kappa with a lag of ~0.2 s.
double sma_from_normal_force(double force_n, double area_cm2, double gravity = kStandardGravity,
                             double bottom_tilt_rad = 0.0);

}  // namespace seeddem::analysis::tray
