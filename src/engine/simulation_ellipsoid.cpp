// True-ellipsoid contacts of the step loop (the rest is in simulation.cpp).
// Geometry: contact/ellipsoid_contact.hpp (common normal by maximising the
// support-function separation, Newton with a warm start); force: the same
// Hertz-Mindlin kernel as spheres with R* from the local curvatures, the
// lever arms from the contact point. Entries that are spheres meet an
// ellipsoid as a ball (equal semi-axes); sphere-sphere pairs of a mixed
// scene take the sphere kernel.
//
// Cost structure (scaling/shapes/README.md, issue 19): per step every
// entry's frame (R, M = R A^2 R^T) is computed once, so a pair costs
// no quaternion or matrix product of its own; a listed pair whose bounding
// spheres are apart costs one distance; a pair inside them starts from the
// last step's normal, which for a pair still apart is a separating
// direction (one support evaluation proves it) and for a persistent contact
// converges in one to three Newton steps. The normal is kept per pair while
// the bounding spheres overlap, carried through list rebuilds, migration
// and checkpoints with the contact history (HistoryRecord::normal).
#include <cmath>
#include <cstdio>

#include "engine/simulation.hpp"
#include "engine/sphere_pair.hpp"

namespace seeddem {

Ellipsoid Simulation::entry_ellipsoid(const Particles& cp, int i) const {
  if (is_ellipsoid(cp, i)) return {cp.x[i], cp.q[i], shapes.shapes[cp.shape[i]].axes};
  return {cp.x[i], Quat::Identity(), Vec3::Constant(cp.radius[i])};
}

namespace {
// The frames (R, M) and motion bounds of up to 4 ellipsoid entries at once:
// the arithmetic of ellipsoid_frame() lane by lane, vectorised across the
// entries. Motion: |x - x_ref| plus the chord 2 r_max sin(theta/2) of the
// rotation since the rebuild (sin(theta/2) = |vec(q_ref^-1 q)|, exact for
// unit quaternions).
constexpr int kLanes = 4;
struct FrameLanes {
  double qw[kLanes], qx[kLanes], qy[kLanes], qz[kLanes];
  double rw[kLanes], rx[kLanes], ry[kLanes], rz[kLanes];  // q at the rebuild
  double a2[3][kLanes];
  double R[3][3][kLanes], M[3][3][kLanes], chord[kLanes];
};
inline void frame_lanes(FrameLanes& L) {
  for (int l = 0; l < kLanes; ++l) {
    const double inv = 1.0 / std::sqrt(L.qw[l] * L.qw[l] + L.qx[l] * L.qx[l] + L.qy[l] * L.qy[l] +
                                       L.qz[l] * L.qz[l]);
    const double w = L.qw[l] * inv, x = L.qx[l] * inv, y = L.qy[l] * inv, z = L.qz[l] * inv;
    const double tx = 2 * x, ty = 2 * y, tz = 2 * z;
    const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x,
                 tyy = ty * y, tyz = tz * y, tzz = tz * z;
    L.R[0][0][l] = 1 - (tyy + tzz), L.R[0][1][l] = txy - twz, L.R[0][2][l] = txz + twy;
    L.R[1][0][l] = txy + twz, L.R[1][1][l] = 1 - (txx + tzz), L.R[1][2][l] = tyz - twx;
    L.R[2][0][l] = txz - twy, L.R[2][1][l] = tyz + twx, L.R[2][2][l] = 1 - (txx + tyy);
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j)
        L.M[i][j][l] = L.M[j][i][l] = L.R[i][0][l] * L.R[j][0][l] * L.a2[0][l] +
                                      L.R[i][1][l] * L.R[j][1][l] * L.a2[1][l] +
                                      L.R[i][2][l] * L.R[j][2][l] * L.a2[2][l];
    // vec(q_ref^-1 q) = w_ref v - w v_ref - v_ref x v (unnormalised q: its
    // norm is 1 to rounding, renormalised every step by the rotation).
    const double cx =
        L.rw[l] * L.qx[l] - L.qw[l] * L.rx[l] - (L.ry[l] * L.qz[l] - L.rz[l] * L.qy[l]);
    const double cy =
        L.rw[l] * L.qy[l] - L.qw[l] * L.ry[l] - (L.rz[l] * L.qx[l] - L.rx[l] * L.qz[l]);
    const double cz =
        L.rw[l] * L.qz[l] - L.qw[l] * L.rz[l] - (L.rx[l] * L.qy[l] - L.ry[l] * L.qx[l]);
    L.chord[l] = std::sqrt(cx * cx + cy * cy + cz * cz);
  }
}
}  // namespace

void Simulation::update_ellipsoid_frames() {
  const Particles& p = contact_view();
  const std::size_t n = p.size();
  if (ell_frame_.size() < n) {  // grows at rebuilds only
    ell_frame_.resize(n);
    ell_msym_.resize(n);
  }
  int idx[kLanes];
  int count = 0;
  FrameLanes L;
  auto flush = [&] {
    for (int l = count; l < kLanes; ++l) {  // idle lanes: identity
      L.qw[l] = L.rw[l] = 1.0;
      L.qx[l] = L.qy[l] = L.qz[l] = L.rx[l] = L.ry[l] = L.rz[l] = 0.0;
      for (int d = 0; d < 3; ++d) L.a2[d][l] = 1.0;
    }
    frame_lanes(L);
    for (int l = 0; l < count; ++l) {
      const int i = idx[l];
      EllipsoidFrame& f = ell_frame_[i];
      const Vec3& axes = shapes.shapes[p.shape[i]].axes;
      f.center = p.x[i];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) f.R(r, c) = L.R[r][c][l], f.M(r, c) = L.M[r][c][l];
      f.axes = axes;
      f.inv_axes2 = axes.cwiseProduct(axes).cwiseInverse();
      f.r_max = axes.maxCoeff();
      f.abc = axes.prod();
      ell_msym_[i] = sym3(f.M);
      ell_motion_[i] = (p.x[i] - ell_xref_[i]).norm() + 2.0 * f.r_max * L.chord[l];
    }
    count = 0;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (is_ellipsoid(p, static_cast<int>(i))) {
      const Quat& q = p.q[i];
      const Quat& q0 = ell_qref_[i];
      const Vec3& axes = shapes.shapes[p.shape[i]].axes;
      L.qw[count] = q.w(), L.qx[count] = q.x(), L.qy[count] = q.y(), L.qz[count] = q.z();
      L.rw[count] = q0.w(), L.rx[count] = q0.x(), L.ry[count] = q0.y(), L.rz[count] = q0.z();
      for (int d = 0; d < 3; ++d) L.a2[d][count] = axes[d] * axes[d];
      idx[count++] = static_cast<int>(i);
      if (count == kLanes) flush();
      continue;
    }
    // A sphere among ellipsoids: a ball, whose surface does not move when
    // it turns.
    EllipsoidFrame& f = ell_frame_[i];
    const double r = p.radius[i];
    f.center = p.x[i];
    f.R.setIdentity();
    f.M = (r * r) * Mat3::Identity();
    f.inv_axes2 = Vec3::Constant(1.0 / (r * r));
    f.axes = Vec3::Constant(r);
    f.r_max = r;
    f.abc = r * r * r;
    ell_msym_[i] = sym3(f.M);
    ell_motion_[i] = (p.x[i] - ell_xref_[i]).norm();
  }
  if (count > 0) flush();
}

void Simulation::count_search(const EllipsoidContact& c, std::int64_t gid_a, std::int64_t gid_b) {
  ++counters_.ellipsoid_searches;
  counters_.ellipsoid_newton_steps += c.iterations;
  if (c.converged) return;
  if (counters_.ellipsoid_search_failures++ == 0)
    std::fprintf(stderr,
                 "warning: the ellipsoid contact search did not converge (bodies %lld and %lld, "
                 "step %lld): the best normal found is used; further failures are only counted "
                 "(summary.json cost.ellipsoid_search_failures)\n",
                 static_cast<long long>(gid_a), static_cast<long long>(gid_b), step_);
}

namespace {
// w.d > sqrt(qa) + sqrt(qb) without a square root (both sides >= 0 squared,
// twice): p > 0, t = p^2 - qa - qb > 0 and t^2 > 4 qa qb.
inline bool separates(double p, double qa, double qb) {
  if (p <= 0.0) return false;
  const double t = p * p - qa - qb;
  return t > 0.0 && t * t > 4.0 * qa * qb;
}
}  // namespace

void Simulation::pair_forces_ellipsoids() {
  Particles& p = contact_view();
  const std::size_t nlocal = p.n_local;
  const double dt = cfg_.dt;
  update_ellipsoid_frames();
  counters_.ellipsoid_listed_pairs += static_cast<long long>(pairs_.size());
  SpherePairView view(p, pairs_);
  view.record = record_contacts_ ? pair_force_.data() : nullptr;  // contact output
  // Pass 1, every listed pair: those proved apart are done here; the pairs
  // with a force to compute go to work_k_, in list order: k for a pair to
  // search, -(k + 1) for a sphere-sphere pair of a mixed scene. Counted in
  // registers, stored once (the counters live in memory the compiler cannot
  // keep in registers across the loop's stores).
  long long certified = 0, skipped = 0;
  work_k_.clear();  // capacity kept: no allocation in the step
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.first[k], b = pairs_.second[k];
    if (!is_ellipsoid(p, a) && !is_ellipsoid(p, b)) {
      work_k_.push_back(-static_cast<long long>(k) - 1);
      continue;
    }
    const Vec3 d = p.x[a] - p.x[b];
    const double rsum = p.radius[a] + p.radius[b];
    Vec3& warm = pair_warm_[k];
    if (d.squaredNorm() < rsum * rsum) {
      // Inside the bounding spheres. Most such pairs of a bed are
      // neighbours, not contacts (5.6 of 6.6 a body in the vibrated bed),
      // and the last normal, still separating, proves it exactly with one
      // support evaluation: s(w) = w.d - h_a(w) - h_b(w) > 0. Once proved
      // with gap s, the pair stays apart along the same normal while the
      // two surfaces have moved by less than s (ell_motion_): no evaluation
      // until then (half the gap is kept as the margin, so the skip implies
      // the evaluation would prove it too, rounding included).
      const double moved = ell_motion_[a] + ell_motion_[b];
      double qa, qb, wd;
      if (moved < pair_clear_[k] && ell_skip_) {
        ++certified;
        ++skipped;
      } else if (warm.squaredNorm() > 0.25 &&
                 separates(wd = warm.dot(d), qa = quadratic_form(ell_msym_[a], warm),
                           qb = quadratic_form(ell_msym_[b], warm))) {
        ++certified;  // apart
        const double gap = (wd - std::sqrt(qa) - std::sqrt(qb)) / warm.norm();
        // Below a nanometre-scale gap (rounding of the bounds) no skip.
        pair_clear_[k] = gap > 1e-6 * rsum ? 0.5 * gap - moved : -1.0;
      } else {
        // Otherwise the search (pass 2). It changes the normal, so an
        // earlier proof no longer stands for the certificate.
        pair_clear_[k] = -1.0;
        work_k_.push_back(static_cast<long long>(k));
        continue;
      }
    } else {
      // Bounding spheres apart: no contact, and the normal is forgotten,
      // so the pair's state depends on its trajectory only (not on when
      // the lists were rebuilt: restarts continue bit for bit).
      warm.setZero();
      pair_clear_[k] = -1.0;
    }
    if (pairs_.touching[k]) {
      pairs_.touching[k] = 0;
      pairs_.xi[k].setZero();
      pairs_.roll[k].setZero();
    }
  }
  // Pass 2, the searches, from the last normal; they return at the first
  // separating direction (exact_gap = false). Persistent contacts (a last
  // normal) are tracked kTrackBatch at a time (ellipsoid_track_batch, the
  // same arithmetic as a single call); what a tracking step does not settle,
  // and pairs without a last normal, take the full search.
  work_out_.resize(work_k_.size());
  TrackPair batch[kTrackBatch];
  std::size_t slot[kTrackBatch];
  int nb = 0;
  auto run_batch = [&] {
    EllipsoidContact res[kTrackBatch];
    bool settled[kTrackBatch];
    ellipsoid_track_batch(batch, nb, res, settled);
    for (int l = 0; l < nb; ++l)
      work_out_[slot[l]] = settled[l] ? res[l]
                                      : ellipsoid_ellipsoid(*batch[l].a, *batch[l].b,
                                                            batch[l].warm, false, false);
    nb = 0;
  };
  for (std::size_t j = 0; j < work_k_.size(); ++j) {
    if (work_k_[j] < 0) continue;
    const std::size_t k = static_cast<std::size_t>(work_k_[j]);
    const int a = pairs_.first[k], b = pairs_.second[k];
    Vec3& warm = pair_warm_[k];
    if (!(warm.squaredNorm() > 0.25)) {  // new pair: the cold start
      work_out_[j] = ellipsoid_ellipsoid(ell_frame_[a], ell_frame_[b], &warm, false);
      continue;
    }
    batch[nb] = TrackPair{&ell_frame_[a], &ell_frame_[b], &ell_msym_[a], &ell_msym_[b], &warm};
    slot[nb++] = j;
    if (nb == kTrackBatch) run_batch();
  }
  if (nb > 0) run_batch();
  // Pass 3, the forces, in list order (the same order of the sums as one
  // pass over the list).
  for (std::size_t j = 0; j < work_k_.size(); ++j) {
    if (work_k_[j] < 0) {
      sphere_pair_force<true>(view, static_cast<std::size_t>(-work_k_[j] - 1), materials_, dt,
                              cfg_.rolling, counters_.contacts_started, contact_power_);
      continue;
    }
    const std::size_t k = static_cast<std::size_t>(work_k_[j]);
    const int a = pairs_.first[k], b = pairs_.second[k];
    const EllipsoidContact& c = work_out_[j];
    count_search(c, p.gid[a], p.gid[b]);
    if (!c.touching || c.overlap <= 0.0) {
      if (pairs_.touching[k]) {
        pairs_.touching[k] = 0;
        pairs_.xi[k].setZero();
        pairs_.roll[k].setZero();
      }
      continue;
    }
    counters_.contacts_started += pairs_.touching[k] == 0;
    pairs_.touching[k] = 1;
    ell_overlap_[k] = c.overlap;  // for the diagnostics at this pose
    ell_reff_[k] = c.r_eff;
    ContactGeometry g;
    g.normal = c.normal;  // from b towards a (a has the lower gid)
    g.overlap = c.overlap;
    g.r_eff = c.r_eff;
    g.m_eff = pairs_.m_eff[k];
    const Vec3 arm_a = c.point - p.x[a], arm_b = c.point - p.x[b];
    g.v_contact = p.v[a] + p.omega[a].cross(arm_a) - p.v[b] - p.omega[b].cross(arm_b);
    g.omega_a = p.omega[a];
    g.omega_b = p.omega[b];
    g.arm_a = arm_a.norm();
    g.arm_b = arm_b.norm();
    g.mass_a = p.mass[a];
    g.mass_b = p.mass[b];
    const PairCoefficients& coef = materials_.coeff(p.material[a], p.material[b]);
    const ContactResult r = hertz_mindlin(coef, g, dt, pairs_.xi[k], cfg_.rolling, &pairs_.roll[k]);
    if (record_contacts_) pair_force_[k] = r.force;
    if (static_cast<std::size_t>(a) < nlocal) {
      contact_power_.add(r);
      p.f[a] += r.force;
      p.torque[a] += arm_a.cross(r.force) + r.rolling_torque;
    }
    if (static_cast<std::size_t>(b) < nlocal) {
      p.f[b] -= r.force;
      p.torque[b] += -arm_b.cross(r.force) + r.rolling_torque_b;
    }
  }
  counters_.ellipsoid_certificates += certified;
  counters_.ellipsoid_certificates_skipped += skipped;
  ell_cache_valid_ = true;
}

bool Simulation::ellipsoid_facet_hit(const EllipsoidFrame& world, const Particles& cp, int i,
                                     const Wall& wall, const Facet& f, WallHit& hit) const {
  // Work in the wall's body frame, where the facets are stored. A wall that
  // only translates (R = I) sees the world frame shifted; a turning wall
  // rotates the frame's matrices (no new quaternion).
  EllipsoidFrame e = wall.pose.R == Mat3::Identity()
                         ? world
                         : ellipsoid_frame_in(world, wall.pose.R.transpose(), Vec3::Zero());
  e.center = wall.pose.to_body(cp.x[i]);
  EllipsoidContact c;
  switch (f.kind) {
    case FacetKind::plane:
      c = ellipsoid_plane(e, f.a, f.n);
      break;
    case FacetKind::triangle:
      c = ellipsoid_triangle(e, f.a, f.b, f.c);
      break;
    case FacetKind::rectangle: {
      // Two-sided, like the sphere's rectangle: the face towards the centre.
      const Vec3 n = (e.center - f.a).dot(f.n) >= 0 ? f.n : Vec3(-f.n);
      const Vec3 Mn = e.M * n;
      const Vec3 low = e.center - Mn / std::sqrt(n.dot(Mn)) - f.a;  // support point along -n
      if (std::abs(low.dot(f.u)) <= f.hu && std::abs(low.dot(f.w)) <= f.hw) {
        c = ellipsoid_plane(e, f.a, n);
      } else {
        // Near the rim: the deeper of the rectangle's two triangles.
        const Vec3 p00 = f.a - f.hu * f.u - f.hw * f.w, p10 = f.a + f.hu * f.u - f.hw * f.w;
        const Vec3 p11 = f.a + f.hu * f.u + f.hw * f.w, p01 = f.a - f.hu * f.u + f.hw * f.w;
        const EllipsoidContact c1 = ellipsoid_triangle(e, p00, p10, p11);
        const EllipsoidContact c2 = ellipsoid_triangle(e, p00, p11, p01);
        c = c1.overlap >= c2.overlap ? c1 : c2;
      }
      break;
    }
  }
  if (!c.touching || c.overlap <= 0.0) return false;
  hit.overlap = c.overlap;
  hit.normal_body = c.normal;
  hit.contact_body = c.point;
  hit.r_eff = c.r_eff;
  // The facet's own point: the contact point is midway between the two
  // support points, which lie overlap apart along the normal.
  hit.point_body = c.point + 0.5 * c.overlap * c.normal;
  hit.feature = std::abs(c.normal.dot(f.n)) > 1.0 - 1e-9 ? Feature::face : Feature::edge;
  return true;
}

}  // namespace seeddem
