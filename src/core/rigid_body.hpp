#pragma once
// Rigid-body mass properties of an ellipsoid and the free (torque-free)
// rotation step used for non-spherical particles (issue 6).
//
// Conventions: q maps body to world (x_world = q * x_body); the body frame is
// the principal frame, so the inertia tensor is diag(I) in the body frame and
// inv_I = (1/I1, 1/I2, 1/I3). All inv_I components must be > 0.
//
// Free rotation is the symplectic, time-reversible splitting of the rigid-body
// kinetic energy T = sum_k L_body_k^2 inv_I_k / 2 into its three axial parts,
// each of which is an exact rotation about one body axis, composed in the order
//   1(dt/2) 2(dt/2) 3(dt) 2(dt/2) 1(dt/2)
// (Dullweber, Leimkuhler & McLachlan 1997, J. Chem. Phys. 107, 5840; the
// NO_SQUISH scheme of Miller et al. 2002, J. Chem. Phys. 116, 8649, is the same
// splitting in quaternion-momentum form). It is second order, conserves the
// world angular momentum exactly (L is not modified) and the kinetic energy to
// O(dt^2) with no secular drift. docs/shapes.md has the measured figures.
#include "core/vec.hpp"

namespace seeddem {

// Volume of the ellipsoid with semi-axes (a, b, c): 4/3 pi a b c.
double ellipsoid_volume(const Vec3& axes);

// Principal moments of a solid homogeneous ellipsoid of mass m about its
// centre: (m/5)(b^2+c^2), (m/5)(a^2+c^2), (m/5)(a^2+b^2).
Vec3 ellipsoid_principal_inertia(double mass, const Vec3& axes);

// Free rotation of a rigid body over dt: q (body->world, unit) is advanced; the
// world-frame angular momentum L is constant during free rotation. inv_I are the
// inverse principal moments (body frame = principal frame). Splitting
// 1(dt/2) 2(dt/2) 3(dt) 2(dt/2) 1(dt/2) of exact rotations about the body axes;
// q is renormalised at the end. Torques are applied by the caller as kicks of
// L_world (L += dt/2 * torque) before and after this call.
void free_rotate(Quat& q, const Vec3& L_world, const Vec3& inv_I, double dt);

// free_rotate of up to kRotateBatch bodies at once (the step loop's form):
// the same splitting lane by lane, written so that the compiler vectorises
// it across the bodies (one body's five axial flows are a chain of
// dependent products; four chains side by side fill the vector units).
// Also returns each body's angular velocity at its new orientation from the
// body-frame momentum the flows carry (omega = q diag(inv_I) L_body, one
// rotation instead of angular_velocity's two). Agrees with free_rotate and
// angular_velocity to rounding (test); a batch with a half-angle above 0.1
// rad takes free_rotate body by body.
inline constexpr int kRotateBatch = 4;
void free_rotate_batch(Quat* const q[], const Vec3* const L_world[], const Vec3* const inv_I[],
                       Vec3* const omega[], int count, double dt);

// angular_velocity of up to kRotateBatch bodies at once (vectorised across
// them; equal to it to rounding).
void angular_velocity_batch(const Quat* const q[], const Vec3* const L_world[],
                            const Vec3* const inv_I[], Vec3* const omega[], int count);

// World angular velocity from L: omega = R diag(inv_I) R^T L.
Vec3 angular_velocity(const Quat& q, const Vec3& L_world, const Vec3& inv_I);

// World angular momentum from omega (for initial conditions / restart):
// L = R diag(1/inv_I) R^T omega.
Vec3 angular_momentum(const Quat& q, const Vec3& omega_world, const Vec3& inv_I);

}  // namespace seeddem
