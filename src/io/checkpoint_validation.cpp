#include "io/checkpoint_validation.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "core/shape.hpp"  // kSubShift

namespace seeddem {

namespace {

namespace fs = std::filesystem;

// Owns one HDF5 identifier.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  ~Id() {
    if (id_ >= 0 && close_) close_(id_);
  }
  bool ok() const { return id_ >= 0; }
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Stops the checks: too many problems, or one the others depend on.
struct Stop {};

std::string num(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

class Validator {
 public:
  explicit Validator(std::string path) : path_(std::move(path)) {}

  void run();
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  static constexpr std::size_t kMaxProblems = 8;
  std::string path_;
  std::vector<std::string> problems_;
  hsize_t file_size_ = 0;

  void problem(const std::string& where, const std::string& what) {
    problems_.push_back(where + ": " + what);
    if (problems_.size() >= kMaxProblems) throw Stop{};
  }
  [[noreturn]] void fatal(const std::string& where, const std::string& what) {
    problems_.push_back(where + ": " + what);
    throw Stop{};
  }

  // ---- objects -------------------------------------------------------------
  bool has(hid_t loc, const std::string& name) {
    const htri_t e = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
    return e > 0;
  }
  Id group(hid_t loc, const std::string& where, const std::string& name, bool required = true) {
    if (!has(loc, name)) {
      if (required) problem(where + name, "missing group");
      return {};
    }
    Id g{H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose};
    if (!g.ok()) problem(where + name, "is not a group");
    return g;
  }

  // ---- attributes ----------------------------------------------------------
  // The attribute `name` of `loc` if it exists, is scalar (or one element)
  // and of class `cls`; records a problem otherwise (if required).
  Id attr(hid_t loc, const std::string& where, const char* name, H5T_class_t cls, bool required,
          hsize_t elements = 1) {
    const std::string at = where + " attribute " + name;
    const htri_t e = H5Aexists(loc, name);
    if (e <= 0) {
      if (required) problem(at, "missing");
      return {};
    }
    Id a{H5Aopen(loc, name, H5P_DEFAULT), H5Aclose};
    if (!a.ok()) {
      problem(at, "cannot be opened");
      return {};
    }
    Id type{H5Aget_type(a), H5Tclose};
    Id space{H5Aget_space(a), H5Sclose};
    if (!type.ok() || !space.ok()) {
      problem(at, "unreadable type or shape");
      return {};
    }
    const H5T_class_t have = H5Tget_class(type);
    const char* want = cls == H5T_STRING    ? "a string"
                       : cls == H5T_INTEGER ? "an integer"
                                            : "a floating-point number";
    if (have != cls && !(cls == H5T_FLOAT && have == H5T_INTEGER)) {
      problem(at, std::string("is not ") + want);
      return {};
    }
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n != static_cast<hssize_t>(elements)) {
      problem(at, "has " + std::to_string(n) + " values, expected " + std::to_string(elements));
      return {};
    }
    return a;
  }
  std::optional<long long> int_attr(hid_t loc, const std::string& where, const char* name,
                                    bool required = true) {
    Id a = attr(loc, where, name, H5T_INTEGER, required);
    if (!a.ok()) return std::nullopt;
    long long v = 0;
    if (H5Aread(a, H5T_NATIVE_LLONG, &v) < 0) {
      problem(where + " attribute " + name, "cannot be read as a 64-bit integer");
      return std::nullopt;
    }
    return v;
  }
  std::optional<std::vector<double>> double_attr(hid_t loc, const std::string& where,
                                                 const char* name, bool required,
                                                 hsize_t elements = 1) {
    Id a = attr(loc, where, name, H5T_FLOAT, required, elements);
    if (!a.ok()) return std::nullopt;
    std::vector<double> v(elements);
    if (H5Aread(a, H5T_NATIVE_DOUBLE, v.data()) < 0) {
      problem(where + " attribute " + name, "cannot be read as a number");
      return std::nullopt;
    }
    return v;
  }
  std::optional<std::string> string_attr(hid_t loc, const std::string& where, const char* name,
                                         bool required = true) {
    Id a = attr(loc, where, name, H5T_STRING, required);
    if (!a.ok()) return std::nullopt;
    Id type{H5Aget_type(a), H5Tclose};
    const std::string at = where + " attribute " + name;
    if (H5Tis_variable_str(type) > 0) {
      Id mem{H5Tcopy(H5T_C_S1), H5Tclose};
      H5Tset_size(mem, H5T_VARIABLE);
      H5Tset_cset(mem, H5Tget_cset(type));  // h5py writes UTF-8
      char* s = nullptr;
      if (H5Aread(a, mem, &s) < 0) {
        problem(at, "cannot be read");
        return std::nullopt;
      }
      std::string v = s ? s : "";
      H5free_memory(s);
      return v;
    }
    const std::size_t size = H5Tget_size(type);
    if (size == 0 || size > file_size_) {
      problem(at, "has an impossible size " + std::to_string(size));
      return std::nullopt;
    }
    std::string v(size, '\0');
    if (H5Aread(a, type, v.data()) < 0) {
      problem(at, "cannot be read");
      return std::nullopt;
    }
    v.resize(std::strlen(v.c_str()));
    return v;
  }

  // ---- datasets ------------------------------------------------------------
  // Reads dataset `loc/name` if it is `cls` (integer or float), 1-D when
  // `width` == 0 else 2-D with `width` columns, and has `rows` rows (any when
  // rows < 0). Records a problem and returns false otherwise.
  template <class T>
  bool read(hid_t loc, const std::string& where, const std::string& name, long long rows, int width,
            std::vector<T>& out, bool required = true, hsize_t* rows_out = nullptr,
            hsize_t* width_out = nullptr) {
    const std::string at = where + name;
    out.clear();
    if (!has(loc, name)) {
      if (required) problem(at, "missing dataset");
      return false;
    }
    Id d{H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose};
    if (!d.ok()) {
      problem(at, "is not a dataset");
      return false;
    }
    Id type{H5Dget_type(d), H5Tclose};
    Id space{H5Dget_space(d), H5Sclose};
    if (!type.ok() || !space.ok()) {
      problem(at, "unreadable type or shape");
      return false;
    }
    constexpr bool integral = std::is_integral_v<T>;
    const H5T_class_t cls = H5Tget_class(type);
    if (integral ? cls != H5T_INTEGER : (cls != H5T_FLOAT && cls != H5T_INTEGER)) {
      problem(at, integral ? "is not integer" : "is not floating-point");
      return false;
    }
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[H5S_MAX_RANK] = {};
    if (rank < 0 || H5Sget_simple_extent_dims(space, dims, nullptr) < 0) {
      problem(at, "unreadable shape");
      return false;
    }
    auto shape_text = [&] {
      std::string s = "(";
      for (int k = 0; k < rank; ++k) s += (k ? ", " : "") + std::to_string(dims[k]);
      return s + (rank == 1 ? ",)" : ")");
    };
    const std::string want_rows = rows >= 0 ? std::to_string(rows) : std::string("n");
    const std::string want =
        width == 0 ? "(" + want_rows + ",)" : "(" + want_rows + ", " + std::to_string(width) + ")";
    // width 0: 1-D; > 0: 2-D of that width; < 0: either (time series).
    const bool shape_ok = width == 0  ? rank == 1
                          : width > 0 ? rank == 2 && dims[1] == static_cast<hsize_t>(width)
                                      : rank == 1 || (rank == 2 && dims[1] > 0);
    if (!shape_ok) {
      problem(at, "has shape " + shape_text() + ", expected " + want);
      return false;
    }
    if (rows >= 0 && dims[0] != static_cast<hsize_t>(rows)) {
      problem(at, "has " + std::to_string(dims[0]) + " rows, expected " + std::to_string(rows) +
                      (rows_hint_.empty() ? std::string() : " (" + rows_hint_ + ")"));
      return false;
    }
    const hsize_t w = rank == 2 ? dims[1] : 1;
    // No seeddem checkpoint holds more data than its file (uncompressed
    // storage): a larger declared extent is a crafted one (and would make
    // this read allocate it).
    const double bytes = static_cast<double>(dims[0]) * static_cast<double>(w) * sizeof(T);
    if (bytes > static_cast<double>(file_size_) + 4096) {
      problem(at, "declares " + shape_text() + " elements, more than the file's " +
                      std::to_string(file_size_) + " bytes hold");
      return false;
    }
    out.resize(static_cast<std::size_t>(dims[0] * w));
    if (!out.empty() && H5Dread(d, integral ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, H5S_ALL,
                                H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
      problem(at, "cannot be read (damaged, or its values do not fit 64 bits)");
      out.clear();
      return false;
    }
    if (rows_out) *rows_out = dims[0];
    if (width_out) *width_out = w;
    return true;
  }
  std::string rows_hint_;  // why `rows` is expected (for the message)

  // Every value finite (and > 0 / >= 0 when asked); the first bad one named.
  enum class Sign { any, positive, non_negative };
  void finite(const std::string& at, const std::vector<double>& v, std::size_t width,
              Sign sign = Sign::any) {
    for (std::size_t k = 0; k < v.size(); ++k) {
      const double x = v[k];
      const char* bad = !std::isfinite(x)                         ? "not finite"
                        : sign == Sign::positive && !(x > 0)      ? "not positive"
                        : sign == Sign::non_negative && !(x >= 0) ? "negative"
                                                                  : nullptr;
      if (bad) {
        problem(at, "row " + std::to_string(k / width) +
                        (width > 1 ? " column " + std::to_string(k % width) : std::string()) +
                        " is " + num(x) + " (" + bad + ")");
        return;
      }
    }
  }

  // ---- the checkpoint's parts ----------------------------------------------
  long long particles_ = 0, inserted_ = 0, walls_ = -1, regions_ = -1, materials_ = -1;
  std::int64_t gid_limit_ = 0;
  std::string gid_limit_name_;
  long long shapes_ = 0;
  bool multisphere_ = false, shaped_ = false;
  std::optional<std::vector<double>> domain_;

  void root(hid_t file);
  void materials(hid_t file);
  void shapes(hid_t file);
  void particles(hid_t file);
  void history(hid_t file);
  void walls(hid_t file);
  void series(hid_t file);
  void state(hid_t file);
  // A particle key of a contact: a gid, or (multi-sphere) gid << kSubShift | k.
  bool key_ok(std::int64_t key) const {
    const std::int64_t body = multisphere_ ? (key >> kSubShift) : key;
    return key >= 0 && body < gid_limit_;
  }
};

void Validator::root(hid_t f) {
  const std::string at = "/";
  const auto layout = int_attr(f, at, "checkpoint_layout", false);
  if (!layout) {
    fatal("/ attribute checkpoint_layout",
          "not a SeedDEM checkpoint (no valid checkpoint_layout attribute)");
  }
  if (*layout != kCheckpointLayout) {
    const auto version = string_attr(f, at, "code_version", false);
    fatal("/ attribute checkpoint_layout", "checkpoint layout " + std::to_string(*layout) +
                                               " (written by seeddem " + version.value_or("?") +
                                               ") but this seeddem reads layout " +
                                               std::to_string(kCheckpointLayout));
  }
  for (const char* s : {"scene_name", "scene_type", "input_file", "input_scene", "input_overrides",
                        "code_version", "git", "wall_names", "region_names"})
    string_attr(f, at, s);
  if (const auto ranks = int_attr(f, at, "ranks"); ranks && *ranks < 1)
    problem("/ attribute ranks", std::to_string(*ranks) + " (must be >= 1)");
  const auto step = int_attr(f, at, "step");
  const auto time = double_attr(f, at, "time", true);
  const auto dt = double_attr(f, at, "dt", true);
  if (step && *step < 0) problem("/ attribute step", std::to_string(*step) + " is negative");
  if (time && !(std::isfinite((*time)[0]) && (*time)[0] >= 0))
    problem("/ attribute time", num((*time)[0]) + " (must be finite and >= 0)");
  if (dt && !(std::isfinite((*dt)[0]) && (*dt)[0] > 0))
    problem("/ attribute dt", num((*dt)[0]) + " (must be finite and > 0)");
  if (step && time && dt && *step >= 0 && std::isfinite((*time)[0]) && (*dt)[0] > 0 &&
      std::isfinite((*dt)[0])) {
    // time advances by dt every step: round-off only (summing dt N times
    // errs by at most ~N eps relative: 1e-8 after 1e8 steps; allowed 1e-7).
    const double t = (*time)[0], expect = static_cast<double>(*step) * (*dt)[0];
    if (!(std::abs(t - expect) <= 0.5 * (*dt)[0] + 1e-7 * std::abs(expect)))
      problem("/ attribute time", num(t) + " s does not match step " + std::to_string(*step) +
                                      " x dt " + num((*dt)[0]) + " s = " + num(expect) + " s");
  }
  const auto particles = int_attr(f, at, "particles");
  const auto inserted = int_attr(f, at, "inserted_particles");
  if (particles && *particles < 0)
    problem("/ attribute particles", std::to_string(*particles) + " is negative");
  if (inserted && *inserted < 0)
    problem("/ attribute inserted_particles", std::to_string(*inserted) + " is negative");
  if (particles && inserted && *particles > *inserted)
    problem("/ attribute particles", std::to_string(*particles) +
                                         " particles, more than the run inserted "
                                         "(inserted_particles " +
                                         std::to_string(*inserted) + ")");
  if (H5Aexists(f, "factory_particles") > 0)  // written since the factories (issue 25)
    if (const auto fac = int_attr(f, at, "factory_particles");
        fac && inserted && (*fac < 0 || *fac > *inserted))
      problem("/ attribute factory_particles",
              std::to_string(*fac) + " (must be in [0, inserted_particles " +
                  std::to_string(*inserted) + "])");
  if (!particles || !inserted || *particles < 0 || *inserted < *particles) throw Stop{};
  particles_ = *particles;
  inserted_ = *inserted;
  // Global ids are below gid_limit (recorded since issue 23; ids are not
  // dense, the metering box drops inserted particles). Older checkpoints:
  // below 2^57, so that sub-sphere keys (gid << kSubShift) cannot overflow.
  gid_limit_ = std::int64_t{1} << (63 - kSubShift);
  gid_limit_name_ = "2^57 (sub-sphere keys gid << 6 must fit 63 bits)";
  if (H5Aexists(f, "gid_limit") > 0) {
    if (const auto g = int_attr(f, at, "gid_limit")) {
      if (*g < *particles || *g < *inserted || *g > gid_limit_)
        problem("/ attribute gid_limit", std::to_string(*g) +
                                             " (must be >= the particles and inserted_particles "
                                             "attributes and <= 2^57)");
      else
        gid_limit_ = *g, gid_limit_name_ = "gid_limit " + std::to_string(*g);
    }
  }
  if (const auto w = string_attr(f, at, "wall_names", false))
    walls_ = static_cast<long long>(lines_of(*w).size());
  if (const auto r = string_attr(f, at, "region_names", false))
    regions_ = static_cast<long long>(lines_of(*r).size());
  // Recorded since issue 23 (older checkpoints have neither).
  if (const auto g = double_attr(f, at, "gravity", false, 3)) finite("/ attribute gravity", *g, 3);
  if (H5Aexists(f, "domain") > 0) {
    domain_ = double_attr(f, at, "domain", true, 6);
    if (domain_) {
      finite("/ attribute domain", *domain_, 6);
      for (int c = 0; c < 3; ++c)
        if (!((*domain_)[c] < (*domain_)[3 + c])) {
          problem("/ attribute domain", "min >= max along axis " + std::to_string(c));
          domain_.reset();
          break;
        }
    }
  }
}

void Validator::materials(hid_t f) {
  Id g = group(f, "/", "materials");
  if (!g.ok()) return;
  const auto names = string_attr(g, "/materials", "names");
  if (!names) return;
  const long long nm = static_cast<long long>(lines_of(*names).size());
  if (nm < 1) problem("/materials attribute names", "no material");
  materials_ = nm;
  rows_hint_ = "one per material of the names attribute";
  std::vector<double> v;
  if (read(g, "/materials/", "density", nm, 0, v))
    finite("/materials/density", v, 1, Sign::positive);
  if (read(g, "/materials/", "youngs_modulus", nm, 0, v))
    finite("/materials/youngs_modulus", v, 1, Sign::positive);
  if (read(g, "/materials/", "poisson", nm, 0, v)) {
    finite("/materials/poisson", v, 1);
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!(v[k] > -1 && v[k] < 0.5)) {
        problem("/materials/poisson",
                "row " + std::to_string(k) + " is " + num(v[k]) + " (must be in (-1, 0.5))");
        break;
      }
  }
  rows_hint_.clear();
}

void Validator::shapes(hid_t f) {
  if (!has(f, "shapes")) return;
  shaped_ = true;
  Id g = group(f, "/", "shapes");
  if (!g.ok()) return;
  const auto names = string_attr(g, "/shapes", "names");
  const auto kinds = string_attr(g, "/shapes", "kinds");
  if (!names || !kinds) throw Stop{};
  const std::vector<std::string> kind = lines_of(*kinds);
  const long long ns = static_cast<long long>(lines_of(*names).size());
  if (static_cast<long long>(kind.size()) != ns)
    problem("/shapes attribute kinds",
            std::to_string(kind.size()) + " kinds for " + std::to_string(ns) + " names");
  for (const std::string& k : kind) {
    if (k == "multisphere") multisphere_ = true;
    if (k != "multisphere" && k != "ellipsoid") {
      problem("/shapes attribute kinds", "unknown kind '" + k + "'");
      break;
    }
  }
  shapes_ = ns;
  rows_hint_ = "one per shape of the names attribute";
  std::vector<double> v;
  if (read(g, "/shapes/", "semi_axes", ns, 3, v))
    finite("/shapes/semi_axes", v, 3, Sign::non_negative);
  if (read(g, "/shapes/", "bounding_radius", ns, 0, v))
    finite("/shapes/bounding_radius", v, 1, Sign::positive);
  if (read(g, "/shapes/", "volume", ns, 0, v)) finite("/shapes/volume", v, 1, Sign::positive);
  hsize_t np = 0;
  std::vector<double> radius;
  rows_hint_.clear();
  const bool have_radius = read(g, "/shapes/", "sphere_radius", -1, 0, radius, true, &np);
  if (have_radius) finite("/shapes/sphere_radius", radius, 1, Sign::positive);
  rows_hint_ = "one per sub-sphere (sphere_radius)";
  if (have_radius && read(g, "/shapes/", "sphere_offset", static_cast<long long>(np), 3, v))
    finite("/shapes/sphere_offset", v, 3);
  std::vector<std::int64_t> start;
  rows_hint_ = "one per shape, plus one";
  if (read(g, "/shapes/", "sphere_start", ns + 1, 0, start) && have_radius) {
    bool ok = start.front() == 0 && start.back() == static_cast<std::int64_t>(np);
    for (std::size_t k = 1; ok && k < start.size(); ++k) ok = start[k] >= start[k - 1];
    if (!ok)
      problem("/shapes/sphere_start",
              "not a non-decreasing list from 0 to the sub-sphere count " + std::to_string(np));
  }
  rows_hint_.clear();
}

void Validator::particles(hid_t f) {
  Id g = group(f, "/", "particles");
  if (!g.ok()) return;
  const long long n = particles_;
  rows_hint_ = "the particles attribute";
  const std::string at = "/particles/";
  std::vector<std::int64_t> ids;
  if (read(g, at, "gid", n, 0, ids)) {
    for (std::size_t k = 0; k < ids.size(); ++k)
      if (ids[k] < 0 || ids[k] >= gid_limit_) {
        problem("/particles/gid", "row " + std::to_string(k) + " is " + std::to_string(ids[k]) +
                                      " (global ids are 0 to " + gid_limit_name_ + " - 1)");
        break;
      }
    std::vector<std::int64_t> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
    if (dup != sorted.end())
      problem("/particles/gid", "global id " + std::to_string(*dup) + " appears more than once");
  }
  if (read(g, at, "material", n, 0, ids) && materials_ >= 1)
    for (std::size_t k = 0; k < ids.size(); ++k)
      if (ids[k] < 0 || ids[k] >= materials_) {
        problem("/particles/material", "row " + std::to_string(k) + " is material " +
                                           std::to_string(ids[k]) + " of " +
                                           std::to_string(materials_) + " (/materials)");
        break;
      }
  std::vector<double> v;
  if (read(g, at, "radius", n, 0, v)) finite(at + "radius", v, 1, Sign::positive);
  if (read(g, at, "mass", n, 0, v)) finite(at + "mass", v, 1, Sign::positive);
  if (read(g, at, "inv_mass", n, 0, v)) finite(at + "inv_mass", v, 1, Sign::non_negative);
  if (read(g, at, "inv_inertia", n, 0, v)) finite(at + "inv_inertia", v, 1, Sign::non_negative);
  if (read(g, at, "x", n, 3, v)) {
    finite(at + "x", v, 3);
    if (domain_) {
      // Inside the domain (a margin of its size on each side: positions
      // far outside are not a state the run could have reached).
      const std::vector<double>& d = *domain_;
      for (std::size_t k = 0; k < v.size(); ++k) {
        const int c = static_cast<int>(k % 3);
        const double span = d[3 + c] - d[c];
        if (std::isfinite(v[k]) && (v[k] < d[c] - span || v[k] > d[3 + c] + span)) {
          problem(at + "x", "row " + std::to_string(k / 3) + " is far outside the domain (" +
                                num(v[k]) + " m along axis " + std::to_string(c) + ")");
          break;
        }
      }
    }
  }
  for (const char* name : {"v", "omega", "f", "torque"})
    if (read(g, at, name, n, 3, v)) finite(at + name, v, 3);
  const bool any_body =
      has(g, "shape") || has(g, "q") || has(g, "angmom") || has(g, "inv_inertia_body");
  if (any_body && !shaped_) problem("/shapes", "missing (the particles have shape data)");
  if (shaped_ || any_body) {
    if (read(g, at, "shape", n, 0, ids))
      for (std::size_t k = 0; k < ids.size(); ++k)
        if (ids[k] < 0 || ids[k] >= shapes_) {
          problem("/particles/shape", "row " + std::to_string(k) + " is shape " +
                                          std::to_string(ids[k]) + " of " +
                                          std::to_string(shapes_) + " (/shapes)");
          break;
        }
    if (read(g, at, "q", n, 4, v)) {
      finite(at + "q", v, 4);
      for (std::size_t k = 0; k + 3 < v.size(); k += 4) {
        const double norm = std::sqrt(v[k] * v[k] + v[k + 1] * v[k + 1] + v[k + 2] * v[k + 2] +
                                      v[k + 3] * v[k + 3]);
        if (std::isfinite(norm) && std::abs(norm - 1) > 1e-6) {
          problem(at + "q", "row " + std::to_string(k / 4) + " is not a unit quaternion (norm " +
                                num(norm) + ")");
          break;
        }
      }
    }
    if (read(g, at, "angmom", n, 3, v)) finite(at + "angmom", v, 3);
    if (read(g, at, "inv_inertia_body", n, 3, v))
      finite(at + "inv_inertia_body", v, 3, Sign::non_negative);
  }
  rows_hint_.clear();
}

void Validator::history(hid_t f) {
  Id g = group(f, "/", "history");
  if (!g.ok()) return;
  for (const char* which : {"pair", "wall"}) {
    const std::string at = std::string("/history/") + which;
    Id h = group(g, "/history/", which);
    if (!h.ok()) continue;
    std::vector<std::int64_t> keys;
    hsize_t m = 0;
    if (!read(h, at + "/", "keys", -1, 2, keys, true, &m)) continue;
    const bool pair = std::strcmp(which, "pair") == 0;
    for (std::size_t k = 0; k < m; ++k) {
      const std::int64_t a = keys[2 * k], b = keys[2 * k + 1];
      const bool ok =
          key_ok(a) && (pair ? key_ok(b) : (b >= 0 && (walls_ < 0 || (b >> 32) < walls_)));
      if (!ok) {
        problem(
            at + "/keys",
            "row " + std::to_string(k) + " (" + std::to_string(a) + ", " + std::to_string(b) +
                ") names no " + (pair ? "particle pair" : "particle and wall") + " of the run (" +
                "global ids below " + std::to_string(gid_limit_) +
                (pair || walls_ < 0 ? std::string() : ", " + std::to_string(walls_) + " walls") +
                ")");
        break;
      }
    }
    // Every spring dataset of the group has one row per contact (keys).
    rows_hint_ = "one per contact, as " + at + "/keys";
    std::vector<double> v;
    if (read(h, at + "/", "xi", static_cast<long long>(m), 3, v)) finite(at + "/xi", v, 3);
    for (const char* opt : {"normal", "rolling_spring"})
      if (read(h, at + "/", opt, static_cast<long long>(m), 3, v, false))
        finite(at + "/" + opt, v, 3);
    rows_hint_.clear();
  }
}

void Validator::walls(hid_t f) {
  Id g = group(f, "/", "walls");
  if (!g.ok()) return;
  const auto names = string_attr(g, "/walls", "names");
  if (!names) return;
  const long long nw = static_cast<long long>(lines_of(*names).size());
  if (walls_ >= 0 && nw != walls_)
    problem("/walls attribute names",
            std::to_string(nw) + " walls, the wall_names attribute has " + std::to_string(walls_));
  walls_ = nw;
  rows_hint_ = "one per wall of the names attribute";
  std::vector<double> pose;
  if (read(g, "/walls/", "pose", nw, 21, pose)) {
    finite("/walls/pose", pose, 21);
    for (std::size_t w = 0; w + 21 <= pose.size(); w += 21) {
      // R must be a rotation (orthonormal, det +1) up to round-off.
      double worst = 0;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          double dot = 0;
          for (int k = 0; k < 3; ++k) dot += pose[w + 3 * r + k] * pose[w + 3 * c + k];
          worst = std::max(worst, std::abs(dot - (r == c ? 1.0 : 0.0)));
        }
      if (!(worst <= 1e-6)) {
        problem("/walls/pose",
                "row " + std::to_string(w / 21) +
                    ": R (columns 0-8) is not a rotation (|R R^T - I| = " + num(worst) + ")");
        break;
      }
    }
  }
  std::vector<std::int64_t> driven;
  if (read(g, "/walls/", "driven", nw, 0, driven))
    for (std::size_t k = 0; k < driven.size(); ++k)
      if (driven[k] != 0 && driven[k] != 1) {
        problem("/walls/driven",
                "row " + std::to_string(k) + " is " + std::to_string(driven[k]) + " (0 or 1)");
        break;
      }
  rows_hint_.clear();
}

void Validator::series(hid_t f) {
  Id g = group(f, "/", "series");
  if (!g.ok()) return;
  for (const char* table : {"thermo", "signals"}) {
    const std::string at = std::string("/series/") + table;
    Id t = group(g, "/series/", table, false);
    if (!t.ok()) continue;
    const auto cols = string_attr(t, at, "columns");
    if (!cols) continue;
    long long rows = -1;
    std::string first;
    std::map<std::string, hsize_t> width;
    for (const std::string& c : lines_of(*cols)) {
      std::vector<double> v;
      hsize_t r = 0, w = 0;
      // The thermo columns are read row by row up to the time column's
      // length (restore_run); the scenes' signals may differ in length
      // (the tray's post-run signals).
      const bool same_rows = std::strcmp(table, "thermo") == 0;
      rows_hint_ = rows < 0 ? std::string() : "as " + at + "/" + first;
      if (!read(t, at + "/", c, same_rows ? rows : -1, -1, v, true, &r, &w)) continue;
      Id d{H5Dopen2(t, c.c_str(), H5P_DEFAULT), H5Dclose};
      string_attr(d, at + "/" + c, "unit");
      if (rows < 0) rows = static_cast<long long>(r), first = c;
      width[c] = w;
    }
    rows_hint_.clear();
    if (std::strcmp(table, "thermo") != 0) continue;
    // restore_run's columns, with the widths of the walls and regions.
    for (const char* need :
         {"time", "kinetic_energy", "contacts", "max_overlap_ratio", "mean_height"})
      if (!width.count(need)) problem(at, std::string("no column ") + need);
    const std::pair<const char*, long long> wide[] = {
        {"wall_force", 3 * walls_},    {"wall_torque", 3 * walls_},
        {"wall_power", walls_},        {"wall_position", 3 * walls_},
        {"wall_rotation", 9 * walls_}, {"region_force", 3 * regions_}};
    for (const auto& [name, w] : wide) {
      const auto it = width.find(name);
      if (it == width.end()) {
        if (std::strcmp(name, "wall_force") == 0 && walls_ > 0) problem(at, "no column wall_force");
        continue;
      }
      if (w >= 0 && static_cast<long long>(it->second) != w)
        problem(at + "/" + name, "has " + std::to_string(it->second) + " columns, expected " +
                                     std::to_string(w) + " (the run's walls / regions)");
    }
    for (const char* one : {"time", "kinetic_energy", "contacts", "max_overlap_ratio",
                            "mean_height", "load_imbalance"})
      if (const auto it = width.find(one); it != width.end() && it->second != 1)
        problem(at + "/" + one, "has " + std::to_string(it->second) + " columns, expected 1");
  }
}

void Validator::state(hid_t f) {
  Id g = group(f, "/", "state");
  if (!g.ok()) return;
  // Values the restart turns into counts or indices (must be finite) and
  // fixed sizes (-1: any, -2: even, -3: 9 or 10, the ledger before and
  // since the factories' inserted energy).
  const std::map<std::string, long long> known = {{"ledger", -3},
                                                  {"factory.next_gid", 1},
                                                  {"run.totals", 5},
                                                  {"vtk.entries", -2},
                                                  {"tray.counters", 2},
                                                  {"metering.refill", 3}};
  for (const char* table : {"scene", "output"}) {
    const std::string at = std::string("/state/") + table;
    Id t = group(g, "/state/", table, false);  // absent when it has no key
    if (!t.ok()) continue;
    const auto cols = string_attr(t, at, "columns");
    if (!cols) continue;
    for (const std::string& c : lines_of(*cols)) {
      std::vector<double> v;
      hsize_t r = 0;
      if (!read(t, at + "/", c, -1, 0, v, true, &r)) continue;
      Id d{H5Dopen2(t, c.c_str(), H5P_DEFAULT), H5Dclose};
      string_attr(d, at + "/" + c, "unit");
      auto it = known.find(c);
      // factory.N: batches, inserted, mass, missed (engine/particle_factory.hpp)
      const long long want = it != known.end()         ? it->second
                             : c.rfind("factory.", 0) == 0 ? 4
                                                           : 0;
      if (it == known.end() && want == 0) continue;
      if ((want >= 0 && static_cast<long long>(r) != want) || (want == -2 && r % 2 != 0) ||
          (want == -3 && r != 9 && r != 10))
        problem(at + "/" + c, "has " + std::to_string(r) + " values, expected " +
                                  (want == -2   ? std::string("an even count")
                                   : want == -3 ? std::string("9 or 10")
                                                : std::to_string(want)));
      finite(at + "/" + c, v, 1);
    }
  }
}

void Validator::run() {
  std::error_code ec;
  if (!fs::is_regular_file(path_, ec)) fatal(path_, "not a file");
  file_size_ = static_cast<hsize_t>(fs::file_size(path_, ec));
  if (ec) fatal(path_, "cannot read its size: " + ec.message());
  if (H5Fis_hdf5(path_.c_str()) <= 0) fatal(path_, "not an HDF5 file");
  Id file{H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (!file.ok()) fatal(path_, "cannot be opened as HDF5 (damaged?)");
  root(file);
  materials(file);
  shapes(file);
  particles(file);
  walls(file);  // before history: the wall count bounds the wall keys
  history(file);
  series(file);
  state(file);
}

}  // namespace

void validate_checkpoint_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Validator v(path);
  try {
    v.run();
  } catch (const Stop&) {
  } catch (const std::bad_alloc&) {
    throw CheckpointInvalid("invalid checkpoint " + path + ": a dataset too large to read");
  }
  H5Eclear2(H5E_DEFAULT);
  if (v.problems().empty()) return;
  std::string what = "invalid checkpoint " + path + ": ";
  for (std::size_t k = 0; k < v.problems().size(); ++k) what += (k ? "; " : "") + v.problems()[k];
  throw CheckpointInvalid(what);
}

void validate_checkpoint(MPI_Comm comm, const std::string& path) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string error;
  if (rank == 0) {
    try {
      validate_checkpoint_file(path);
    } catch (const std::exception& e) {
      error = *e.what() ? e.what() : "invalid checkpoint " + path;
    }
  }
  long long len = static_cast<long long>(error.size());
  MPI_Bcast(&len, 1, MPI_LONG_LONG, 0, comm);
  error.resize(static_cast<std::size_t>(len));
  if (len > 0) MPI_Bcast(error.data(), static_cast<int>(len), MPI_CHAR, 0, comm);
  if (!error.empty()) throw CheckpointInvalid(error);
}

}  // namespace seeddem
