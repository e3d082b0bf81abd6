#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "core/step_count.hpp"
#include "engine/insertion.hpp"
#include "engine/particle_factory.hpp"
#include "io/stl_reader.hpp"
#include "scenes/scene.hpp"
#include "scenes/scene_util.hpp"

namespace seeddem {

namespace {

using scene_util::fmt;

// Memory per particle: particle arrays (~ 15 doubles + 3 ints) + ~8
// neighbour pairs of (2 ints + spring + flag), x1.5 for vector growth and
// ghosts (the figure `seeddem check` prints).
constexpr double kBytesPerParticle = (18.0 * 8 + 8 * (2 * 4 + 24 + 1)) * 1.5;

// The memory a scene may need: this node's physical memory, or less when
// SEEDDEM_MEMORY_LIMIT (bytes) says so (a shared node, the fuzz harness);
// 0 if unknown.
double physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
  double have = pages > 0 && size > 0 ? static_cast<double>(pages) * static_cast<double>(size) : 0;
  if (const char* lim = std::getenv("SEEDDEM_MEMORY_LIMIT")) {
    char* end = nullptr;
    const double v = std::strtod(lim, &end);
    if (end != lim && *end == '\0' && v > 0 && (have <= 0 || v < have)) have = v;
  }
  return have;
}

Material parse_material(const InputNode& n) {
  Material m;
  m.name = n.string("name");
  m.density = n.positive("density");
  m.youngs_modulus = n.positive("youngs_modulus");
  m.poisson = n.in_range("poisson", -1.0, 0.5, true, true);
  n.finish();
  return m;
}

// A file named in the scene: relative paths are relative to the scene
// file's folder.
std::string beside_scene(const InputNode& n, const std::string& file) {
  if (file.empty() || file[0] == '/') return file;
  const std::string& sf = n.file();
  const auto slash = sf.rfind('/');
  return slash == std::string::npos ? file : sf.substr(0, slash + 1) + file;
}

// A tabulated translation from a CSV file (relative paths: relative to the
// scene file): rows "t, dx, dy, dz" (s, m), times strictly increasing, at
// least 2 rows; a first line that is not numbers is a header, '#' starts a
// comment. Every problem names the CSV's line and the key (exit 2).
void read_motion_table(const InputNode& n, MotionLaw& m) {
  const std::string file = n.string("file");
  const std::string path = beside_scene(n, file);
  std::ifstream in(path);
  if (!in) n.fail("file", "cannot open '" + path + "'");
  std::string line;
  int lineno = 0;
  bool header = false;
  constexpr std::size_t kMaxRows = 10000000;
  while (std::getline(in, line)) {
    ++lineno;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    std::istringstream row(line);
    std::vector<std::string> tok;
    for (std::string t; row >> t;) tok.push_back(t);
    if (tok.empty()) continue;  // blank or comment
    double v[4];
    bool numeric = tok.size() == 4;
    for (int k = 0; numeric && k < 4; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(tok[k].c_str(), &end);
      numeric = end != tok[k].c_str() && *end == '\0';
    }
    if (!numeric && m.table_t.empty() && !header) {
      header = true;  // the first line of words: a header
      continue;
    }
    if (!numeric)
      n.fail("file", file + ":" + std::to_string(lineno) + ": expected 4 numbers t, dx, dy, dz");
    if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3])))
      n.fail("file", file + ":" + std::to_string(lineno) + ": not a finite number");
    if (!m.table_t.empty() && !(v[0] > m.table_t.back()))
      n.fail("file", file + ":" + std::to_string(lineno) + ": time " + std::to_string(v[0]) +
                         " s does not follow " + std::to_string(m.table_t.back()) +
                         " s (times must increase strictly)");
    if (m.table_t.size() >= kMaxRows) n.fail("file", file + ": more than 1e7 rows");
    m.table_t.push_back(v[0]);
    m.table_d.emplace_back(v[1], v[2], v[3]);
  }
  if (m.table_t.size() < 2)
    n.fail("file", file + ": " + std::to_string(m.table_t.size()) +
                       " rows; a motion table needs at least 2 (t, dx, dy, dz)");
}

MotionLaw parse_motion(const InputNode& n) {
  MotionLaw m;
  if (auto s = n.optional_child("sine")) {
    m.translation = MotionLaw::Translation::sine;
    const Vec3 d = s->vec3("direction");
    if (d.norm() == 0) s->fail("direction", "must not be the zero vector");
    m.direction = d.normalized();
    m.amplitude = s->positive("amplitude");
    m.frequency = s->positive("frequency");
    m.phase = s->number("phase", 0.0);
    m.translation_start = s->number("start", 0.0);
    s->finish();
  }
  if (auto l = n.optional_child("linear")) {
    if (m.translation != MotionLaw::Translation::none)
      l->fail("", "give either 'sine' or 'linear', not both");
    m.translation = MotionLaw::Translation::linear;
    m.velocity = l->vec3("velocity");
    m.translation_start = l->number("start", 0.0);
    l->finish();
  }
  if (auto tb = n.optional_child("table")) {
    if (m.translation != MotionLaw::Translation::none)
      tb->fail("", "give one of 'sine', 'linear' or 'table'");
    m.translation = MotionLaw::Translation::table;
    read_motion_table(*tb, m);
    tb->finish();
  }
  if (auto r = n.optional_child("rotation")) {
    m.rotates = true;
    const Vec3 a = r->vec3("axis");
    if (a.norm() == 0) r->fail("axis", "must not be the zero vector");
    m.axis = a.normalized();
    m.center = r->vec3("center", Vec3::Zero());
    m.angular_velocity = r->number("angular_velocity");
    m.rotation_start = r->number("start", 0.0);
    r->finish();
  }
  n.finish();
  return m;
}

// `stl_note`: for a mesh wall, what `seeddem check` prints about its file
// (triangles and bounding box, so an STL in mm instead of m shows).
Wall parse_wall(const InputNode& n, const MaterialTable& mats, std::string* stl_note) {
  Wall w;
  w.name = n.string("name");
  const std::string mat = n.string("material");
  w.material = mats.index_of(mat);
  if (w.material < 0) n.fail("material", "unknown material '" + mat + "'");
  const std::string type = n.choice("type", {"plane", "rectangle", "box", "mesh"});
  if (type == "plane") {
    const Vec3 nn = n.vec3("normal");
    if (nn.norm() == 0) n.fail("normal", "must not be the zero vector");
    w.facets.push_back(make_plane(n.vec3("point"), nn));
  } else if (type == "rectangle") {
    const Vec3 u = n.vec3("u"), v = n.vec3("w");
    if (u.norm() == 0 || v.norm() == 0 || u.normalized().cross(v.normalized()).norm() < 1e-9)
      n.fail("u", "u and w must be non-zero and not parallel");
    const double lu = n.positive("length_u"), lw = n.positive("length_w");
    w.facets.push_back(make_rectangle(n.vec3("center"), u, v, 0.5 * lu, 0.5 * lw));
  } else if (type == "box") {
    const Vec3 lo = n.vec3("min"), hi = n.vec3("max");
    if ((hi.array() <= lo.array()).any()) n.fail("max", "must exceed 'min' in every coordinate");
    int faces = 0;
    const std::vector<std::string> names =
        n.has("faces") ? n.strings("faces")
                       : std::vector<std::string>{"bottom", "xmin", "xmax", "ymin", "ymax"};
    if (!n.has("faces")) n.number("faces", 0.0);  // mark as known
    const std::vector<std::pair<std::string, int>> all = {{"bottom", kBottom}, {"top", kTop},
                                                          {"xmin", kXmin},     {"xmax", kXmax},
                                                          {"ymin", kYmin},     {"ymax", kYmax}};
    for (const std::string& f : names) {
      int bit = 0;
      for (const auto& [nm, b] : all)
        if (nm == f) bit = b;
      if (!bit) n.fail("faces", "'" + f + "' is not one of bottom, top, xmin, xmax, ymin, ymax");
      faces |= bit;
    }
    if (!faces) n.fail("faces", "a box needs at least one face");
    w.facets = make_box_facets(lo, hi, faces);
  } else {
    const std::string file = n.string("file");
    const std::string path = beside_scene(n, file);
    const double scale = n.positive("scale", 1.0);
    TriangleSoup soup;
    try {
      soup = read_stl(path, scale);
    } catch (const std::exception& e) {
      n.fail("file", e.what());
    }
    for (std::size_t t = 0; t < soup.size(); ++t)
      w.facets.push_back(make_triangle(soup.a[t], soup.b[t], soup.c[t]));
    if (stl_note) {
      Vec3 lo = soup.a[0], hi = soup.a[0];
      for (std::size_t t = 0; t < soup.size(); ++t)
        for (const Vec3& v : {soup.a[t], soup.b[t], soup.c[t]}) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
      const Vec3 ext = hi - lo;
      *stl_note = file + ": " + std::to_string(soup.size()) + " triangles, x " + fmt(lo.x()) +
                  ".." + fmt(hi.x()) + ", y " + fmt(lo.y()) + ".." + fmt(hi.y()) + ", z " +
                  fmt(lo.z()) + ".." + fmt(hi.z()) + " m (scale " + fmt(scale) + "; extent " +
                  fmt(ext.maxCoeff(), " m") + ")";
    }
  }
  if (auto m = n.optional_child("motion")) w.motion = parse_motion(*m);
  for (const InputNode& r : n.optional_list("regions")) {
    WallRegion reg;
    reg.name = r.string("name");
    reg.lo = r.vec3("min");
    reg.hi = r.vec3("max");
    if ((reg.hi.array() < reg.lo.array()).any())
      r.fail("max", "must not be below 'min' in any coordinate");
    r.finish();
    w.regions.push_back(reg);
  }
  n.finish();
  return w;
}

// The fewest sub-spheres of `method` whose clump fits `axes`
// (clump_fit_problem), 0 if none up to the fill's largest k does.
int fewest_fitting_spheres(const Vec3& axes, ClumpMethod method) {
  const bool chain = method == ClumpMethod::chain;
  const int last = chain ? kMaxClumpSpheres : kMaxClumpSpheres - 1;
  for (int k = chain ? 1 : 6; k <= last; k += chain ? 2 : 4) {
    try {
      if (clump_fit_problem(fill_ellipsoid(axes, k, method)).empty()) return k;
    } catch (const std::invalid_argument&) {
      return 0;  // the fill cannot take these semi-axes at all
    }
  }
  return 0;
}

// Random sequential addition packs at most about 38 % (insertion.cpp); a
// factory's batch must fit well below it, or most of it is carried over.
constexpr double kFactoryBatchFill = 0.2;

// An insertion with `rate` (a factory, engine/particle_factory.hpp): the
// particle kind `kind` is parsed already; this reads the rate, the source
// (region or face) and the keys a factory refuses.
FactorySpec parse_factory(const InputNode& in, const InsertionSpec& kind, int shape_index,
                          bool random_orientation, const Shape* shape, const SimulationConfig& cfg,
                          double duration) {
  FactorySpec f;
  f.name = in.path();
  f.kind = kind;
  f.shape = shape_index;
  f.random_orientation = random_orientation;
  if (shape) {
    f.body_mass = kind.density * shape->volume;
    f.body_inertia = ellipsoid_principal_inertia(f.body_mass, shape->axes);
    f.bounding_radius = shape->bounding_radius;
  }
  for (const char* k : {"method", "spacing", "jitter", "max_overlap", "angular_velocity"})
    if (in.has(k))
      in.fail(k,
              "applies to a one-off insertion only (a factory, with 'rate', places its "
              "particles at random, at rest or at 'velocity')");
  f.kind.velocity = in.vec3("velocity", Vec3::Zero());
  if (!f.kind.velocity.allFinite() || f.kind.velocity.norm() > 1e3)
    in.fail("velocity", "each component must be finite, |v| <= 1000 m/s");
  const double r = f.max_radius();
  const Vec3 v = f.kind.velocity;
  // The source first (the interval's default depends on it).
  if (in.has("region") == in.has("face"))
    in.fail("region", "give a factory either 'region' (a box) or 'face' (a parallelogram)");
  if (in.has("region")) {
    const InputNode reg = in.child("region");
    f.source = FactorySpec::Source::box;
    f.lo = reg.vec3("min");
    f.hi = reg.vec3("max");
    reg.finish();
    if (((f.hi - f.lo).array() < 2.0 * r).any())
      in.fail("region", "smaller than one particle (largest radius " + fmt(r, " m") + ")");
  } else {
    const InputNode fc = in.child("face");
    f.source = FactorySpec::Source::face;
    f.origin = fc.vec3("origin");
    f.edge_a = fc.vec3("edge_a");
    f.edge_b = fc.vec3("edge_b");
    fc.finish();
    if (!(f.edge_a.cross(f.edge_b).norm() > 0))
      in.fail("face", "edge_a and edge_b must not be parallel");
    const Vec3 n = f.edge_a.cross(f.edge_b).normalized();
    if (!(std::abs(v.dot(n)) > 1e-6 * v.norm()) || v.norm() == 0)
      in.fail("velocity",
              "a face factory needs a velocity through its face (the side the particles go to)");
    if (f.edge_a.norm() < 2.0 * r || f.edge_b.norm() < 2.0 * r)
      in.fail("face",
              "an edge is shorter than one particle (largest diameter " + fmt(2 * r, " m") + ")");
  }
  const InputNode rate = in.child("rate");
  if (rate.has("count_per_s") == rate.has("mass_per_s"))
    rate.fail("count_per_s", "give exactly one of 'count_per_s' and 'mass_per_s'");
  f.count_rate = rate.positive("count_per_s", 0.0);
  f.mass_rate = rate.positive("mass_per_s", 0.0);
  f.start = rate.in_range("start", 0.0, 0.0, 1e12, false, true);
  f.end = rate.positive("end", duration);
  if (!(f.end > f.start)) rate.fail("end", "must be later than start (" + fmt(f.start, " s") + ")");
  if (!(f.start < duration))
    rate.fail("start", "at or after the end of the run (simulation.duration " +
                           fmt(duration, " s") + "): the factory would insert nothing");
  // Interval: by default the time a particle needs to clear one diameter
  // (at its velocity through the face, or at its speed or falling from rest
  // in a box), so a batch does not land on the last one.
  double clear = std::numeric_limits<double>::infinity();
  const double v_out = f.source == FactorySpec::Source::face
                           ? std::abs(v.dot(f.edge_a.cross(f.edge_b).normalized()))
                           : v.norm();
  if (v_out > 0) clear = 2.0 * r / v_out;
  if (f.source == FactorySpec::Source::box && cfg.gravity.norm() > 0)
    clear = std::min(clear, std::sqrt(4.0 * r / cfg.gravity.norm()));
  if (rate.has("interval")) {
    f.interval = rate.positive("interval");
  } else if (std::isfinite(clear)) {
    f.interval = clear;
  } else {
    rate.fail("interval", "no default without gravity or velocity: give the time between batches");
  }
  rate.finish();
  double volume = 0;
  std::vector<Vec3> corners;
  if (f.source == FactorySpec::Source::box) {
    volume = (f.hi - f.lo).prod();
    corners = {f.lo + Vec3::Constant(r), f.hi - Vec3::Constant(r)};
  } else {
    volume = f.edge_a.cross(f.edge_b).norm() * f.face_depth();
    const Vec3 n = f.face_normal();
    for (double sa : {0.0, 1.0})
      for (double sb : {0.0, 1.0})
        for (double d : {r, r + f.face_depth()})
          corners.push_back(f.origin + sa * f.edge_a + sb * f.edge_b + d * n);
  }
  for (const Vec3& c : corners)
    if (((c.array()) < cfg.domain.lo.array()).any() || ((c.array()) > cfg.domain.hi.array()).any())
      in.fail(in.has("region") ? "region" : "face",
              "particle centres would lie outside simulation.domain");
  // One batch must fit its source.
  const double v_mean =
      shape ? shape->volume
            : 4.0 / 3.0 * M_PI * kind.radius_mean * kind.radius_mean * kind.radius_mean;
  const double batch = f.count_rate > 0 ? f.count_rate * f.interval
                                        : f.mass_rate * f.interval / (kind.density * v_mean);
  const double per_batch_volume = batch * (shape ? 4.0 / 3.0 * M_PI * r * r * r : v_mean);
  if (per_batch_volume > kFactoryBatchFill * volume) {
    std::ostringstream o;
    o.precision(3);
    o << "a batch of " << batch << " particles every " << f.interval << " s would fill "
      << 100.0 * per_batch_volume / volume << " % of the "
      << (in.has("region") ? "region" : "face's layer") << " (random placement packs at most about "
      << 100 * kFactoryBatchFill
      << " %): lower the rate, shorten rate.interval or enlarge the source";
    rate.fail(f.count_rate > 0 ? "count_per_s" : "mass_per_s", o.str());
  }
  if (!(f.capacity() < 1e9))
    rate.fail(f.count_rate > 0 ? "count_per_s" : "mass_per_s",
              "the factory would insert " + fmt(double(f.capacity())) +
                  " particles, more than 10^9: lower the rate or shorten its time");
  return f;
}

}  // namespace

void check_ellipsoid_axes(const InputNode& n, const Vec3& axes) {
  // The pair contact's Newton search is verified up to this ratio
  // (core/shape.hpp, tests/unit/test_ellipsoid_contact.cpp).
  if (!within_ellipsoid_aspect(axes))
    n.fail("semi_axes", "aspect ratio largest / smallest semi-axis " + fmt(aspect_ratio(axes)) +
                            " is above " + fmt(kMaxEllipsoidAspect) +
                            ", the bound up to which the ellipsoid contact search is verified; "
                            "use semi-axes within a ratio of " +
                            fmt(kMaxEllipsoidAspect) + ", or a multi-sphere clump");
}

ClumpTemplate fit_clump(const InputNode& n, const Vec3& axes, long long spheres, ClumpMethod method,
                        bool fill_key) {
  ClumpTemplate t;
  try {
    // (clamped to int: a huge count is refused, never wrapped to a valid one)
    const long long k = std::clamp<long long>(spheres, std::numeric_limits<int>::min(),
                                              std::numeric_limits<int>::max());
    t = fill_ellipsoid(axes, static_cast<int>(k), method);
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    n.fail(fill_key && msg.find("distinct semi-axes") != std::string::npos ? "fill" : "spheres",
           msg);
  }
  // Sub-spheres that coincide, fall apart or leave the seed half empty: name
  // the key to change, `spheres` if another count of the same fill fits,
  // `fill` if only the other fill does, `semi_axes` if no clump does.
  const std::string why = clump_fit_problem(t);
  if (why.empty()) return t;
  const int same = fewest_fitting_spheres(axes, method);
  if (same > 0)
    n.fail("spheres", why + "; the fewest sub-spheres of the " + to_string(method) +
                          " fill that fit these semi-axes: spheres: " + std::to_string(same));
  const ClumpMethod other =
      method == ClumpMethod::chain ? ClumpMethod::triaxial : ClumpMethod::chain;
  const int alt = fill_key ? fewest_fitting_spheres(axes, other) : 0;
  if (alt > 0)
    n.fail("fill", why + "; no " + std::string(to_string(method)) +
                       " clump fits these semi-axes, fill: " + to_string(other) +
                       " with spheres: " + std::to_string(alt) + " does");
  n.fail("semi_axes", why + "; no " +
                          (fill_key ? std::string() : std::string(to_string(method)) + " ") +
                          "clump of up to " + std::to_string(kMaxClumpSpheres) + " sub-spheres" +
                          (fill_key ? " (chain or triaxial)" : "") +
                          " fits these semi-axes (aspect ratio " + fmt(aspect_ratio(axes)) + ")" +
                          (within_ellipsoid_aspect(axes)
                               ? ": use the true ellipsoid"
                               : ": use the true ellipsoid with an aspect ratio of at most " +
                                     fmt(kMaxEllipsoidAspect)));
}

void build_common(Scene& scene, const InputNode& root, MPI_Comm comm) {
  RunPlan& plan = scene.plan;

  // Materials and pair interactions.
  MaterialTable mats;
  for (const InputNode& m : root.list("materials")) {
    const Material mat = parse_material(m);
    if (mats.index_of(mat.name) >= 0) m.fail("name", "material '" + mat.name + "' defined twice");
    mats.add_material(mat);
  }
  for (const InputNode& in : root.list("interactions")) {
    const auto names = in.strings("materials");
    if (names.size() != 2) in.fail("materials", "expected two material names");
    const int a = mats.index_of(names[0]), b = mats.index_of(names[1]);
    if (a < 0 || b < 0)
      in.fail("materials", "unknown material '" + (a < 0 ? names[0] : names[1]) + "'");
    Interaction it;
    it.friction = in.in_range("friction", 0.0, 1e9, false, true);
    it.restitution = in.in_range("restitution", 0.0, 1.0, true, false);
    it.rolling_friction = in.in_range("rolling_friction", 0.0, 0.0, 1e9, false, true);
    it.rolling_damping = in.in_range("rolling_damping", 0.3, 0.0, 10.0, false, false);
    in.finish();
    mats.set_interaction(a, b, it);
  }

  // Contact law.
  SimulationConfig cfg;
  if (auto c = root.optional_child("contact")) {
    c->choice("model", {"hertz_mindlin"}, "hertz_mindlin");
    const std::string rolling =
        c->choice("rolling",
                  {"none", "constant_directional_torque", "relative_velocity_dependent",
                   "elastic_plastic_spring_dashpot"},
                  "none");
    cfg.rolling =
        rolling == "none"                          ? RollingModel::none
        : rolling == "constant_directional_torque" ? RollingModel::constant_directional_torque
        : rolling == "relative_velocity_dependent" ? RollingModel::relative_velocity_dependent
                                                   : RollingModel::elastic_plastic_spring_dashpot;
    c->finish();
  }

  // Simulation settings (time step derived below, once radii are known).
  const InputNode simn = root.child("simulation");
  plan.duration = simn.positive("duration");
  cfg.gravity = simn.vec3("gravity", Vec3(0, 0, -9.81));
  if (cfg.gravity.norm() > 1e4) simn.fail("gravity", "|g| must be <= 1e4 m/s2 (1000 g)");
  const InputNode dom = simn.child("domain");
  cfg.domain.lo = dom.vec3("min");
  cfg.domain.hi = dom.vec3("max");
  if ((cfg.domain.hi.array() <= cfg.domain.lo.array()).any())
    dom.fail("max", "must exceed 'min' in every coordinate");
  // Within 10 km of the origin: cell and lattice counts derived from the
  // domain stay far from integer overflow (a seeder is a metre across).
  if ((cfg.domain.lo.array().abs() > 1e4).any() || (cfg.domain.hi.array().abs() > 1e4).any())
    dom.fail((cfg.domain.lo.array().abs() > 1e4).any() ? "min" : "max",
             "every coordinate must lie within 10 km (1e4 m) of the origin");
  // Periodic axes: a list of axis names, e.g. [x, y].
  if (dom.has("periodic"))
    for (const std::string& a : dom.strings("periodic")) {
      const auto d = std::string("xyz").find(a);
      if (a.size() != 1 || d == std::string::npos)
        dom.fail("periodic", "unknown axis '" + a + "' (expected a list of x, y, z)");
      if (cfg.domain.periodic[d]) dom.fail("periodic", "axis '" + a + "' given twice");
      cfg.domain.periodic[d] = true;
    }
  dom.finish();
  const std::uint64_t seed = static_cast<std::uint64_t>(simn.integer("seed", 12345));

  // Walls.
  std::vector<Wall> walls;
  std::vector<std::pair<std::string, std::string>> stl_notes;
  for (const InputNode& w : root.optional_list("walls")) {
    std::string note;
    walls.push_back(parse_wall(w, mats, &note));
    if (!note.empty()) stl_notes.emplace_back("wall " + walls.back().name, note);
  }

  // Insertions.
  Particles particles;
  int rank = 0, nranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &nranks);
  std::int64_t next_gid = 0;
  long long count = 0;
  double mass = 0;
  double rmin = 1e300, rmax = 0;
  int k = 0;
  std::vector<InsertionSpec> specs;
  ShapeTable shapes;
  std::vector<int> spec_shape;             // per insertion: shape index or -1
  std::vector<FactorySpec> factory_specs;  // insertions with a rate
  for (const InputNode& in : root.list("insertion")) {
    InsertionSpec s;
    const std::string mat = in.string("material");
    s.material = mats.index_of(mat);
    if (s.material < 0) in.fail("material", "unknown material '" + mat + "'");
    s.density = mats.material(s.material).density;
    // A factory (rate) may give a total, or run until its end time.
    const bool factory = in.has("rate");
    if (in.has("count") && in.has("mass"))
      in.fail("count", "give either 'count' or 'mass', not both");
    if (!factory && !in.has("count") && !in.has("mass"))
      in.fail("count", "give exactly one of 'count' and 'mass'");
    s.count = in.integer("count", 0);
    if (in.has("count") && s.count <= 0) in.fail("count", "must be > 0");
    s.total_mass = in.positive("mass", 0.0);
    // Non-spherical seeds: `shape` instead of `radius`.
    int shape_index = -1;
    bool random_orientation = true;
    BodyGroup group;  // for the cost estimate of `seeddem check`
    if (const auto sh = in.optional_child("shape")) {
      if (in.has("radius")) in.fail("radius", "give either 'radius' or 'shape', not both");
      Shape shape;
      const std::string type = sh->choice("type", {"multisphere", "ellipsoid"});
      shape.axes = sh->vec3("semi_axes");
      if ((shape.axes.array() <= 0).any()) sh->fail("semi_axes", "every semi-axis must be > 0");
      shape.volume = ellipsoid_volume(shape.axes);
      if (type == "multisphere") {
        shape.kind = ShapeKind::multisphere;
        const long long k = sh->integer("spheres");
        if (k > kMaxSubSpheres)
          sh->fail("spheres", "at most " + std::to_string(kMaxSubSpheres) + " spheres per body");
        // chain: odd k, round cross-sections; triaxial: even k, reaches a, b, c
        // (core/clump_fill.hpp, docs/shapes.md)
        const ClumpMethod method = sh->choice("fill", {"chain", "triaxial"}, "chain") == "triaxial"
                                       ? ClumpMethod::triaxial
                                       : ClumpMethod::chain;
        const ClumpTemplate t = fit_clump(*sh, shape.axes, k, method, true);
        shape.spheres = t.spheres;
        shape.bounding_radius = t.bounding_radius;
        group.shape = measured::RateShape::multisphere;
        group.spheres = static_cast<int>(t.spheres.size());
        group.triaxial_fill = method == ClumpMethod::triaxial;
      } else {
        shape.kind = ShapeKind::ellipsoid;
        if (sh->has("spheres")) sh->fail("spheres", "applies to type: multisphere only");
        if (sh->has("fill")) sh->fail("fill", "applies to type: multisphere only");
        check_ellipsoid_axes(*sh, shape.axes);
        shape.bounding_radius = shape.axes.maxCoeff();
        group.shape = measured::RateShape::ellipsoid;
      }
      random_orientation = sh->choice("orientation", {"random", "aligned"}, "random") == "random";
      sh->finish();
      shape.name = "shape" + std::to_string(shapes.shapes.size());
      shape_index = static_cast<int>(shapes.shapes.size());
      s.radius_mean = s.radius_min = s.radius_max = shape.bounding_radius;
      shapes.shapes.push_back(shape);
      // A mass target counts bodies (the bounding sphere is heavier).
      if (s.count == 0) {
        const double n = std::ceil(s.total_mass / (s.density * shape.volume));
        s.count = n < 4e18 ? static_cast<long long>(n) : 4'000'000'000'000'000'000LL;
        s.total_mass = 0;
      }
    } else if (in.has("radius") && in.raw()["radius"].IsMap() && in.child("radius").has("table")) {
      // A size distribution from a table: rows {radius, mass_fraction}.
      const InputNode r = in.child("radius");
      const std::vector<InputNode> rows = r.list("table");
      if (rows.empty() || rows.size() > 1000)
        r.fail("table", "give 1 to 1000 rows {radius: m, mass_fraction: 0..1}");
      double sum = 0;
      for (const InputNode& row : rows) {
        s.table_radius.push_back(row.positive("radius"));
        s.table_mass_fraction.push_back(row.in_range("mass_fraction", 0.0, 1.0, false, false));
        row.finish();
        sum += s.table_mass_fraction.back();
      }
      if (!(std::abs(sum - 1.0) <= 1e-6))
        r.fail("table", "the mass fractions sum to " + std::to_string(sum) + ", not 1");
      // Number moments and extremes (spacing, skin and checks use them).
      double n = 0, m1 = 0, m2 = 0;
      s.radius_min = s.radius_max = 0;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const double ri = s.table_radius[i], pi = s.table_mass_fraction[i] / (ri * ri * ri);
        if (s.table_mass_fraction[i] <= 0) continue;
        n += pi, m1 += pi * ri, m2 += pi * ri * ri;
        s.radius_min = s.radius_min == 0 ? ri : std::min(s.radius_min, ri);
        s.radius_max = std::max(s.radius_max, ri);
      }
      s.radius_mean = m1 / n;
      s.radius_std = std::sqrt(std::max(0.0, m2 / n - s.radius_mean * s.radius_mean));
      // One size only: a monodisperse insertion (std may round to a few ulp).
      if (s.radius_min == s.radius_max) s.radius_std = 0, s.radius_mean = s.radius_min;
      r.finish();
    } else if (in.has("radius") && in.raw()["radius"].IsMap()) {
      const InputNode r = in.child("radius");
      s.radius_mean = r.positive("mean");
      s.radius_std = r.in_range("std", 0.0, 0.0, 1e9, false, true);
      s.radius_min = r.positive("min", s.radius_mean);
      s.radius_max = r.positive("max", s.radius_mean);
      if (s.radius_std > 0 && !(s.radius_min <= s.radius_mean && s.radius_mean <= s.radius_max &&
                                s.radius_min < s.radius_max))
        r.fail("min", "need min <= mean <= max and min < max for a distribution");
      r.finish();
    } else {
      s.radius_mean = in.positive("radius");
      s.radius_min = s.radius_max = s.radius_mean;
    }
    if (factory) {
      s.seed = seed + 7919ULL * static_cast<std::uint64_t>(k++);
      FactorySpec f = parse_factory(in, s, shape_index, random_orientation,
                                    shape_index >= 0 ? &shapes.shapes[shape_index] : nullptr, cfg,
                                    plan.duration);
      plan.max_insertion_speed = std::max(plan.max_insertion_speed, s.velocity.norm());
      rmin = std::min(rmin,
                      s.radius_std > 0 || !s.table_radius.empty() ? s.radius_min : s.radius_mean);
      rmax = std::max(rmax, f.max_radius());
      group.bodies = f.capacity();
      plan.body_groups.push_back(group);
      spec_shape.push_back(shape_index);
      specs.push_back(s);
      factory_specs.push_back(std::move(f));
      in.finish();
      continue;
    }
    const InputNode reg = in.child("region");
    s.lo = reg.vec3("min");
    s.hi = reg.vec3("max");
    reg.finish();
    s.method = in.choice("method", {"lattice", "random"}, "lattice") == "lattice"
                   ? InsertionSpec::Method::lattice
                   : InsertionSpec::Method::random;
    s.spacing = in.positive("spacing", 0.0);
    s.jitter = in.in_range("jitter", 0.0, 0.0, 1e9, false, true);
    // A dense insertion may start with overlaps up to this fraction of the
    // radius (for soft_start; 0: sites at least one diameter apart).
    const double allowed_overlap = in.in_range("max_overlap", 0.0, 0.0, 0.5, false, false);
    const double r_big = s.radius_std > 0 ? s.radius_max : s.radius_mean;
    if (s.method == InsertionSpec::Method::random) {
      // Lattice-only keys would be silently ignored.
      for (const char* k : {"spacing", "jitter"})
        if (in.has(k)) in.fail(k, "applies to method: lattice only");
    } else if ((s.spacing > 0 ? s.spacing : 2.2 * r_big) - 2.0 * s.jitter <
               (2.0 - allowed_overlap) * r_big * (1 - 1e-12)) {
      // Neighbouring sites closer than a diameter start with huge overlaps.
      in.fail(in.has("spacing") ? "spacing" : "jitter",
              allowed_overlap > 0
                  ? "lattice spacing - 2 jitter must be >= (2 - max_overlap) x the largest "
                    "radius " +
                        fmt((2.0 - allowed_overlap) * r_big, " m")
                  : "lattice spacing - 2 jitter must be >= the largest diameter " +
                        fmt(2.0 * r_big, " m"));
    }
    if (s.method == InsertionSpec::Method::random && in.has("max_overlap"))
      in.fail("max_overlap", "applies to method: lattice only");
    // Particles whose centre lies outside the domain are lost at the first step.
    if (((s.lo.array() + r_big) < cfg.domain.lo.array()).any() ||
        ((s.hi.array() - r_big) > cfg.domain.hi.array()).any())
      in.fail("region", "particle centres would lie outside simulation.domain");
    s.velocity = in.vec3("velocity", Vec3::Zero());
    plan.max_insertion_speed = std::max(plan.max_insertion_speed, s.velocity.norm());
    // Initial spin (rad/s): a vector for every particle, or {magnitude: W}
    // about a uniformly random axis per particle (Chung & Ooi tests 5-8).
    Vec3 spin = Vec3::Zero();
    double spin_random = 0;
    if (in.has("angular_velocity")) {
      if (in.raw()["angular_velocity"].IsMap()) {
        const InputNode w = in.child("angular_velocity");
        spin_random = w.in_range("magnitude", 0.0, 1e7, false, false);
        w.finish();
      } else {
        spin = in.vec3("angular_velocity");
        if (!spin.allFinite() || spin.norm() > 1e7)
          in.fail("angular_velocity", "each component must be finite, |w| <= 1e7 rad/s");
      }
    }
    // A spinning surface meets its partner faster than the centre does.
    plan.max_insertion_speed = std::max(
        plan.max_insertion_speed, s.velocity.norm() + std::max(spin.norm(), spin_random) * r_big);
    std::mt19937_64 spin_rng(s.seed ^ 0x5b1eULL);
    std::normal_distribution<double> gauss(0.0, 1.0);
    auto spin_of = [&]() -> Vec3 {
      if (spin_random <= 0) return spin;
      Vec3 u(gauss(spin_rng), gauss(spin_rng), gauss(spin_rng));
      while (u.squaredNorm() < 1e-12) u = Vec3(gauss(spin_rng), gauss(spin_rng), gauss(spin_rng));
      return spin_random * u.normalized();
    };
    s.seed = seed + 7919ULL * static_cast<std::uint64_t>(k++);
    in.finish();
    const double r0 = s.radius_std > 0 ? s.radius_min : s.radius_mean;
    const double r1 = s.radius_std > 0 ? s.radius_max : s.radius_mean;
    rmin = std::min(rmin, r0);
    rmax = std::max(rmax, r1);
    // Refused before any particle is drawn (issue 23): inputs whose
    // insertion would not end or would not fit in memory.
    if (const std::string why = insertion_refusal(s); !why.empty()) {
      const auto colon = why.find(": ");
      in.fail(why.substr(0, colon), why.substr(colon + 2));
    }
    {
      // Every rank draws every particle of the scene (below), so one node
      // must hold them all: seeddem check's estimate against its memory.
      const double target = static_cast<double>(estimate_count(s));
      const double need = (static_cast<double>(count) + target) * kBytesPerParticle;
      const double have = physical_memory_bytes();
      if (have > 0 && need > have)
        in.fail(in.has("count") ? "count" : "mass",
                fmt(target) + " particles need about " + fmt(need / 1073741824.0, " GiB") +
                    " (seeddem check's estimate, every rank draws them all at insertion), " +
                    "more than this machine's " + fmt(have / 1073741824.0, " GiB"));
    }
    // Every rank draws the same particles (same seed); rank 0 keeps them
    // and setup() distributes them to their owners.
    try {
      Particles tmp;
      const InsertionResult r = insert_particles(tmp, s, next_gid);
      if (r.inserted == 0) in.fail("", "inserts zero particles");
      next_gid += r.inserted;
      count += r.inserted;
      mass += r.mass;
      if (shape_index >= 0) {
        // Bodies at the bounding spheres' sites (so they start apart), with
        // uniformly random orientations (Shoemake's method) from the seed.
        const Shape& shape = shapes.shapes[shape_index];
        const double m = s.density * shape.volume;
        const Vec3 inertia = ellipsoid_principal_inertia(m, shape.axes);
        std::mt19937_64 rng(s.seed ^ 0x5eedULL);
        std::uniform_real_distribution<double> u01(0.0, 1.0);
        for (std::size_t i = 0; i < tmp.n_local; ++i) {
          Quat q = Quat::Identity();
          if (random_orientation) {
            const double u1 = u01(rng), u2 = 2 * M_PI * u01(rng), u3 = 2 * M_PI * u01(rng);
            q = Quat(std::sqrt(u1) * std::cos(u3), std::sqrt(1 - u1) * std::sin(u2),
                     std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3));
          }
          const Vec3 w = spin_of();  // drawn on every rank: the stream stays in step
          if (rank == 0) {
            const std::size_t b =
                particles.add_body(tmp.gid[i], tmp.material[i], shape_index, shape.bounding_radius,
                                   m, inertia, tmp.x[i], q, tmp.v[i]);
            // L = R I_body R^T w: the body spins at w in the world frame.
            const Mat3 R = particles.q[b].toRotationMatrix();
            particles.angmom[b] = R * inertia.cwiseProduct(R.transpose() * w);
            particles.omega[b] = w;
          }
        }
        mass += m * tmp.n_local - r.mass;  // the body's mass, not its bounding sphere's
      } else if (rank == 0) {
        for (std::size_t i = 0; i < tmp.n_local; ++i) {
          const std::size_t j = particles.add_sphere(tmp.gid[i], tmp.material[i], tmp.radius[i],
                                                     s.density, tmp.x[i], tmp.v[i]);
          particles.omega[j] = spin_of();
        }
      }
      group.bodies = r.inserted;
      plan.body_groups.push_back(group);
      spec_shape.push_back(shape_index);
      specs.push_back(s);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      in.fail("region", e.what());
    }
  }
  if (count == 0 && factory_specs.empty())
    root.fail("insertion", "the scene inserts zero particles");
  // Every material pair that can meet must have an interaction.
  for (const InsertionSpec& s : specs) {
    for (const InsertionSpec& t : specs)
      if (!mats.has_interaction(s.material, t.material))
        root.fail("interactions", "no interaction for materials '" +
                                      mats.material(s.material).name + "' and '" +
                                      mats.material(t.material).name + "'");
    for (const Wall& w : walls)
      if (!mats.has_interaction(s.material, w.material))
        root.fail("interactions", "no interaction for materials '" +
                                      mats.material(s.material).name + "' and '" +
                                      mats.material(w.material).name + "' (wall '" + w.name + "')");
  }

  // Time step: Rayleigh step of the stiffest, smallest particle.
  double t_r = 1e300;
  for (std::size_t k = 0; k < specs.size(); ++k) {
    const InsertionSpec& s = specs[k];
    const Material& m = mats.material(s.material);
    double r0 = s.radius_std > 0 ? s.radius_min : s.radius_mean;
    // Clumps: the smallest sub-sphere (conservative: it carries the body's mass).
    // Ellipsoids: the smallest semi-axis.
    if (spec_shape[k] >= 0) {
      const Shape& sh = shapes.shapes[spec_shape[k]];
      if (sh.kind == ShapeKind::ellipsoid) r0 = std::min(r0, sh.axes.minCoeff());
      for (const SubSphere& ss : sh.spheres) r0 = std::min(r0, ss.radius);
    }
    t_r = std::min(t_r, rayleigh_time_step(r0, m.density, m.youngs_modulus, m.poisson));
  }
  plan.rayleigh_dt = t_r;
  // `timestep` is optional: every key in it has a default.
  const std::optional<InputNode> ts_given = simn.optional_child("timestep");
  const InputNode ts = ts_given ? *ts_given
                                : InputNode(YAML::Node(YAML::NodeType::Map), "simulation.timestep",
                                            std::make_shared<const std::string>(simn.file()));
  const double limit = ts.positive("max_rayleigh_factor", 0.5);
  const bool force = ts.boolean("force", false);
  if (ts.has("dt") && ts.has("rayleigh_factor"))
    ts.fail("dt", "give either 'dt' or 'rayleigh_factor', not both");
  if (ts.has("dt")) {
    plan.dt = ts.positive("dt");
    ts.number("rayleigh_factor", 0.0);
  } else {
    plan.dt = ts.positive("rayleigh_factor", 0.2) * t_r;
    ts.number("dt", 0.0);  // mark as known (for the did-you-mean hint)
  }
  if (plan.dt > limit * t_r && !force) {
    std::ostringstream o;
    o << "time step " << plan.dt << " s is " << plan.dt / t_r << " x the Rayleigh step (" << t_r
      << " s), above the stable limit " << limit
      << "; lower it or set simulation.timestep.force: true";
    ts.fail(ts.has("dt") ? "dt" : "rayleigh_factor", o.str());
  }
  ts.finish();
  cfg.dt = plan.dt;
  cfg.skin = simn.positive("skin", 0.5 * rmax);
  // A periodic axis must be at least two ghost layers long, or a particle
  // would meet its own image (the decomposition refuses it too, later).
  for (int d = 0; d < 3; ++d) {
    const double ghost = 2.0 * rmax + cfg.skin, len = cfg.domain.hi[d] - cfg.domain.lo[d];
    if (cfg.domain.periodic[d] && len < 2.0 * ghost)
      dom.fail("periodic", std::string("axis ") + "xyz"[d] + " is " + fmt(len, " m") +
                               " long, shorter than two ghost layers (2 x " + fmt(ghost, " m") +
                               " = largest diameter + skin): a particle would meet its own image");
  }
  // 0: never sort.
  cfg.sort_interval = static_cast<int>(simn.integer_in("sort_interval", 10, 0, 1000000000));
  if (const auto bal = simn.optional_child("balance")) {
    cfg.balance_threshold = bal->in_range("threshold", 1.05, 1.0, 1e9, false, false);
    cfg.balance_interval = static_cast<int>(bal->integer_in("interval", 1, 1, 1000000000));
    bal->finish();
  }
  cfg.decomposition = simn.choice("decomposition", {"slab", "rcb"}, "slab");
  simn.finish();
  // Checked before the cast (issue 23): 1e300 s gave -2^63 steps and a run
  // that did nothing with exit 0; a time step longer than the run gave 0.
  const double steps = std::ceil(plan.duration / plan.dt - 1e-9);
  if (!(steps <= static_cast<double>(kMaxRunSteps)))
    simn.fail("duration", fmt(plan.duration, " s") + " at dt = " + fmt(plan.dt, " s") + " is " +
                              fmt(steps) + " steps, more than the " + fmt(double(kMaxRunSteps)) +
                              " a run may have");
  if (steps < 1)
    simn.fail("duration", fmt(plan.duration, " s") +
                              " is shorter than one time step (dt = " + fmt(plan.dt, " s") +
                              "); check the duration and the materials' " + "Young's moduli");
  plan.steps = static_cast<long long>(steps);

  scene.sim = std::make_unique<Simulation>(comm, cfg, mats);
  scene.sim->particles = std::move(particles);
  scene.sim->walls = std::move(walls);
  scene.sim->shapes = shapes;
  long long factory_capacity = 0;
  std::vector<std::pair<std::string, std::string>> factory_notes;
  if (!factory_specs.empty()) {
    double bounding = 0, contact = 0;
    for (const FactorySpec& f : factory_specs) {
      bounding = std::max(bounding, f.max_radius());
      contact = std::max(contact, f.max_radius());
      if (f.shape >= 0)
        for (const SubSphere& ss : shapes.shapes[f.shape].spheres)
          contact = std::max(contact, ss.radius);
    }
    for (std::size_t i = 0; i < factory_specs.size(); ++i) {
      const FactorySpec& f = factory_specs[i];
      factory_capacity += f.capacity();
      std::ostringstream o;
      o << (f.count_rate > 0 ? fmt(f.count_rate, " particles/s") : fmt(f.mass_rate, " kg/s"))
        << " from " << fmt(f.start, " s") << " to " << fmt(f.last_time(), " s")
        << ", a batch every " << fmt(f.interval, " s") << " into "
        << (f.source == FactorySpec::Source::box ? "its region" : "the layer behind its face")
        << ", at most " << f.capacity() << " particles";
      factory_notes.emplace_back("factory " + f.name, o.str());
    }
    scene.factories = std::make_unique<ParticleFactories>(std::move(factory_specs), next_gid);
    scene.sim->fixes.push_back(scene.factories.get());
    scene.sim->reserve_insertion_radius(bounding, contact);
  }

  plan.estimated_memory = (count + factory_capacity) * kBytesPerParticle;
  scene.derived = {
      {"particles", std::to_string(count)},
      {"total mass", fmt(mass, " kg")},
      {"radius range", fmt(rmin, " m") + " .. " + fmt(rmax, " m")},
      {"Rayleigh time step", fmt(t_r, " s")},
      {"time step", fmt(plan.dt, " s") + " (" + fmt(plan.dt / t_r) + " x Rayleigh)"},
      {"steps", std::to_string(plan.steps)},
      {"neighbour skin", fmt(cfg.skin, " m")},
      {"walls", std::to_string(scene.sim->walls.size())},
      {"estimated memory", fmt(plan.estimated_memory / 1048576.0, " MiB") + " total"},
  };
  scene.plan.estimated_memory /= nranks;
  for (auto& note : factory_notes) scene.derived.push_back(std::move(note));
  for (auto& note : stl_notes) scene.derived.push_back(std::move(note));
}

}  // namespace seeddem
