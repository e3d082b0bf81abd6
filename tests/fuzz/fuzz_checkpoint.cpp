// libFuzzer harness: the checkpoint validator (validate_checkpoint_file,
// io/checkpoint_validation.hpp), structure-aware. Raw byte mutation of an
// HDF5 file mostly finds crashes in the HDF5 library itself (it is not
// hardened against hostile files), so the fuzz bytes instead drive edits of
// a valid checkpoint through the HDF5 C API: datasets deleted, resized
// (also to huge declared extents), reshaped, retyped, replaced by groups;
// attributes deleted, retyped, given extreme or random values; single
// values set to NaN, infinities, huge or negative numbers. The validator
// must then accept the file or refuse it with CheckpointInvalid; any other
// exception, a crash or a sanitizer report is a bug.
//
// The base checkpoints (spheres; clumps with /shapes) are written here with
// the layout of write_checkpoint (docs/output.md), and checked to pass the
// validator at start-up, so the harness cannot drift into testing only
// refusals.
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/shape.hpp"  // kSubShift
#include "io/checkpoint_validation.hpp"

namespace {

namespace fs = std::filesystem;

std::string g_base[2], g_work;

// ---- writing (HDF5 C API) ------------------------------------------------------

void attr_string(hid_t loc, const char* name, const std::string& v) {
  H5Adelete(loc, name);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(1, v.size()));
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  const std::string padded = v.empty() ? std::string(1, '\0') : v;
  H5Awrite(a, t, padded.data());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}
void attr_vlen_string(hid_t loc, const char* name, const std::string& v) {
  H5Adelete(loc, name);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = v.c_str();
  H5Awrite(a, t, &p);
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}
template <class T>
void attr_num(hid_t loc, const char* name, const std::vector<T>& v, hid_t file_type,
              bool scalar = true) {
  H5Adelete(loc, name);
  const hsize_t n = v.size();
  const hid_t s = scalar && n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t mem = std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  const hid_t a = H5Acreate2(loc, name, file_type, s, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) H5Awrite(a, mem, v.data());
  H5Aclose(a);
  H5Sclose(s);
}
void attr_ll(hid_t loc, const char* name, long long v) {
  attr_num<std::int64_t>(loc, name, {v}, H5T_STD_I64LE);
}
void attr_d(hid_t loc, const char* name, double v) {
  attr_num<double>(loc, name, {v}, H5T_IEEE_F64LE);
}

// Dataset `name` of rows x width (1-D when width == 0), values from `v`
// (repeated or cut), stored as `file_type`; chunked when `chunk` (then the
// declared extent may exceed what is written: nothing is).
template <class T>
void put(hid_t loc, const char* name, const std::vector<T>& v, hsize_t rows, hsize_t width,
         hid_t file_type, bool chunk = false) {
  H5Ldelete(loc, name, H5P_DEFAULT);
  const hsize_t dims[2] = {rows, std::max<hsize_t>(width, 1)};
  const int rank = width == 0 ? 1 : 2;
  const hid_t s = H5Screate_simple(rank, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (chunk) {
    const hsize_t c[2] = {64, std::max<hsize_t>(width, 1)};
    H5Pset_chunk(dcpl, rank, c);
  }
  const hid_t d = H5Dcreate2(loc, name, file_type, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  const hsize_t n = rows * std::max<hsize_t>(width, 1);
  if (d >= 0 && !chunk && n > 0 && n < (1u << 20) && !v.empty()) {
    std::vector<T> data(n);
    for (hsize_t k = 0; k < n; ++k) data[k] = v[k % v.size()];
    H5Dwrite(d, std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
             H5P_DEFAULT, data.data());
  }
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(s);
}
void putd(hid_t loc, const char* name, const std::vector<double>& v, hsize_t rows, hsize_t w) {
  put(loc, name, v, rows, w, H5T_IEEE_F64LE);
}
void puti(hid_t loc, const char* name, const std::vector<std::int64_t>& v, hsize_t rows, hsize_t w,
          hid_t type = H5T_STD_I64LE) {
  put(loc, name, v, rows, w, type);
}
hid_t group(hid_t loc, const char* name) {
  return H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
}

// A small valid checkpoint: 8 particles (gids shuffled), 2 materials,
// 2 walls (1 region), 3 pair and 2 wall springs, a thermo series, the
// output state; `shaped`: multi-sphere clumps (2 shapes) with /shapes.
void write_base(const std::string& path, bool shaped) {
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_attr_phase_change(fcpl, 0, 0);
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
  H5Pclose(fcpl);
  const long long n = 8, step = 120;
  const double dt = 2.5e-6;
  for (const auto& [k, v] : std::vector<std::pair<const char*, const char*>>{
           {"scene_name", "fuzz"},
           {"scene_type", "generic"},
           {"input_file", "fuzz.yaml"},
           {"input_scene", "scene:\n  name: fuzz\n"},
           {"input_overrides", "simulation.duration=0.1\n"},
           {"code_version", "fuzz"},
           {"git", "fuzz"},
           {"units", "SI"},
           {"wall_names", "floor\nlid\n"},
           {"region_names", "floor/sensor\n"}})
    attr_string(f, k, v);
  attr_ll(f, "ranks", 2);
  attr_d(f, "dt", dt);
  attr_ll(f, "checkpoint_layout", seeddem::kCheckpointLayout);
  attr_ll(f, "step", step);
  attr_d(f, "time", step * dt);
  attr_ll(f, "particles", n);
  attr_ll(f, "inserted_particles", 9);  // one was lost
  attr_ll(f, "gid_limit", 10);          // and id 9 was never in the run (dropped at the build)
  attr_num<double>(f, "gravity", {0, 0, -9.81}, H5T_IEEE_F64LE, false);
  attr_num<double>(f, "domain", {-0.05, -0.05, -0.01, 0.05, 0.05, 0.1}, H5T_IEEE_F64LE, false);

  hid_t g = group(f, "materials");
  attr_string(g, "names", "seed\nsteel\n");
  putd(g, "density", {1080, 7800}, 2, 0);
  putd(g, "youngs_modulus", {5e6, 2e11}, 2, 0);
  putd(g, "poisson", {0.25, 0.3}, 2, 0);
  H5Gclose(g);

  g = group(f, "particles");
  puti(g, "gid", {3, 0, 7, 1, 8, 2, 5, 4}, n, 0);
  puti(g, "material", {0, 0, 1, 0, 0, 1, 0, 0}, n, 0, H5T_STD_I32LE);
  putd(g, "radius", {0.001, 0.0012}, n, 0);
  putd(g, "mass", {4.5e-6, 7.8e-6}, n, 0);
  putd(g, "inv_mass", {2.2e5, 1.3e5}, n, 0);
  putd(g, "inv_inertia", {5.5e11, 2.6e11}, n, 0);
  putd(g, "x", {0.001, -0.002, 0.003, 0.004, 0.005, 0.006, -0.007}, n, 3);
  putd(g, "v", {0.1, -0.2, 0.0}, n, 3);
  putd(g, "omega", {1.0, 2.0, -3.0, 0.5}, n, 3);
  putd(g, "f", {1e-5, 0, -4e-5}, n, 3);
  putd(g, "torque", {0, 1e-9, 0}, n, 3);
  if (shaped) {
    puti(g, "shape", {0, 1, 1, 0}, n, 0, H5T_STD_I32LE);
    putd(g, "q", {1, 0, 0, 0, 0.5, 0.5, 0.5, 0.5}, n, 4);
    putd(g, "angmom", {1e-9, 0, 2e-9}, n, 3);
    putd(g, "inv_inertia_body", {5e11, 6e11, 7e11}, n, 3);
  }
  H5Gclose(g);
  if (shaped) {
    g = group(f, "shapes");
    attr_string(g, "names", "pair\ntriple\n");
    attr_string(g, "kinds", "multisphere\nmultisphere\n");
    attr_string(g, "frame", "body frame");
    putd(g, "semi_axes", {0.002, 0.001, 0.001, 0.003, 0.001, 0.001}, 2, 3);
    putd(g, "bounding_radius", {0.002, 0.003}, 2, 0);
    putd(g, "volume", {8e-9, 1.2e-8}, 2, 0);
    puti(g, "sphere_start", {0, 2, 5}, 3, 0);
    putd(g, "sphere_offset", {-0.001, 0, 0, 0.001, 0, 0, -0.002, 0, 0, 0, 0, 0, 0.002, 0, 0}, 5, 3);
    putd(g, "sphere_radius", {0.001}, 5, 0);
    H5Gclose(g);
  }

  g = group(f, "history");
  // Contact keys: gids, or sub-sphere ids (gid << kSubShift | k) for clumps.
  auto key = [&](std::int64_t gid, std::int64_t sub) {
    return shaped ? (gid << seeddem::kSubShift) | sub : gid;
  };
  hid_t h = group(g, "pair");
  puti(h, "keys", {key(0, 0), key(1, 1), key(2, 0), key(3, 0), key(4, 1), key(8, 0)}, 3, 2);
  putd(h, "xi", {1e-7, -2e-7, 0, 3e-8}, 3, 3);
  putd(h, "rolling_spring", {0, 1e-9, 0}, 3, 3);
  H5Gclose(h);
  h = group(g, "wall");
  puti(h, "keys", {key(5, 0), 0, key(7, 1), (std::int64_t{1} << 32) | 3}, 2, 2);
  putd(h, "xi", {2e-7, 0, 1e-7}, 2, 3);
  H5Gclose(h);
  H5Gclose(g);

  g = group(f, "walls");
  attr_string(g, "names", "floor\nlid\n");
  attr_string(g, "pose_columns", "R, c, ref, v_ref, omega");
  std::vector<double> pose(42, 0.0);
  for (int w = 0; w < 2; ++w)
    for (int d = 0; d < 3; ++d) pose[21 * w + 4 * d] = 1.0;
  pose[21 + 11] = 0.05;
  putd(g, "pose", pose, 2, 21);
  puti(g, "driven", {0, 1}, 2, 0, H5T_STD_I32LE);
  H5Gclose(g);

  auto table = [&](hid_t parent, const char* name,
                   const std::vector<std::tuple<const char*, hsize_t, std::vector<double>>>& cols,
                   hsize_t rows) {
    const hid_t t = group(parent, name);
    std::string order;
    for (const auto& [c, w, v] : cols) {
      order += std::string(c) + "\n";
      // rows 0: each column its own length (the state tables), 1-D.
      putd(t, c, v, rows == 0 ? v.size() : rows, w == 1 ? 0 : w);
      const hid_t d = H5Dopen2(t, c, H5P_DEFAULT);
      attr_string(d, "unit", "-");
      H5Dclose(d);
    }
    attr_string(t, "columns", order);
    H5Gclose(t);
  };
  g = group(f, "series");
  table(g, "thermo",
        {{"time", 1, {0.0, 1e-4, 2e-4}},
         {"kinetic_energy", 1, {1e-6}},
         {"contacts", 1, {3}},
         {"max_overlap_ratio", 1, {0.01}},
         {"mean_height", 1, {0.02}},
         {"load_imbalance", 1, {1.0}},
         {"wall_force", 6, {0.1}},
         {"wall_position", 6, {0.0}},
         {"wall_rotation", 18, {1.0}},
         {"region_force", 3, {0.2}}},
        3);
  table(g, "signals", {{"time", 1, {0.0, 1e-4}}, {"sensor", 1, {0.5}}}, 2);
  H5Gclose(g);
  g = group(f, "state");
  table(g, "scene", {{"scene.settled_height", 1, {0.012}}}, 0);
  table(g, "output",
        {{"ledger", 1, {0, 1e-7, 0, 0, 0, 0, 1e-5, 1e-6, 1e-5}},
         {"run.totals", 1, {1.5, 1000, 0.01, 0.3, 1}},
         {"vtk.entries", 1, {0, 0.0, 100, 2.5e-4}}},
        0);
  H5Gclose(g);
  H5Fclose(f);
}

// ---- the fuzz bytes ----------------------------------------------------------------

class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  bool empty() const { return pos_ >= n_; }
  std::uint8_t byte() { return pos_ < n_ ? d_[pos_++] : 0; }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v = v << 8 | byte();
    return v;
  }
  template <class T>
  const T& pick(const std::vector<T>& v) {
    return v[byte() % v.size()];
  }
  std::string text(std::size_t max) {
    const std::size_t len = byte() % (max + 1);
    std::string s;
    for (std::size_t k = 0; k < len && !empty(); ++k) s += static_cast<char>(byte());
    return s;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_, pos_ = 0;
};

const std::vector<std::string> kDatasets = {"materials/density",
                                            "materials/youngs_modulus",
                                            "materials/poisson",
                                            "particles/gid",
                                            "particles/material",
                                            "particles/radius",
                                            "particles/mass",
                                            "particles/inv_mass",
                                            "particles/inv_inertia",
                                            "particles/x",
                                            "particles/v",
                                            "particles/omega",
                                            "particles/f",
                                            "particles/torque",
                                            "particles/shape",
                                            "particles/q",
                                            "particles/angmom",
                                            "particles/inv_inertia_body",
                                            "shapes/semi_axes",
                                            "shapes/bounding_radius",
                                            "shapes/volume",
                                            "shapes/sphere_start",
                                            "shapes/sphere_offset",
                                            "shapes/sphere_radius",
                                            "history/pair/keys",
                                            "history/pair/xi",
                                            "history/pair/rolling_spring",
                                            "history/pair/normal",
                                            "history/wall/keys",
                                            "history/wall/xi",
                                            "walls/pose",
                                            "walls/driven",
                                            "series/thermo/time",
                                            "series/thermo/wall_force",
                                            "series/thermo/region_force",
                                            "series/thermo/contacts",
                                            "series/signals/sensor",
                                            "state/output/ledger",
                                            "state/output/run.totals",
                                            "state/output/vtk.entries",
                                            "state/scene/scene.settled_height"};
const std::vector<std::string> kGroups = {"materials",     "particles",    "shapes",      "history",
                                          "history/pair",  "history/wall", "walls",       "series",
                                          "series/thermo", "state",        "state/output"};
// (object, attribute)
const std::vector<std::pair<std::string, std::string>> kAttributes = {
    {"/", "checkpoint_layout"},
    {"/", "step"},
    {"/", "time"},
    {"/", "dt"},
    {"/", "particles"},
    {"/", "inserted_particles"},
    {"/", "ranks"},
    {"/", "scene_name"},
    {"/", "input_scene"},
    {"/", "input_overrides"},
    {"/", "wall_names"},
    {"/", "region_names"},
    {"/", "gravity"},
    {"/", "domain"},
    {"/", "code_version"},
    {"materials", "names"},
    {"shapes", "names"},
    {"shapes", "kinds"},
    {"walls", "names"},
    {"series/thermo", "columns"},
    {"state/output", "columns"},
    {"series/thermo/time", "unit"}};

double extreme_double(Bytes& b) {
  static const std::vector<double> v = {std::numeric_limits<double>::quiet_NaN(),
                                        std::numeric_limits<double>::infinity(),
                                        -std::numeric_limits<double>::infinity(),
                                        0.0,
                                        -0.0,
                                        -1.0,
                                        1.0,
                                        0.5,
                                        1e308,
                                        -1e308,
                                        5e-324,
                                        9.3e18,
                                        -9.3e18,
                                        99.0,
                                        1e-3};
  const std::uint8_t k = b.byte();
  if (k < 200) return v[k % v.size()];
  std::uint64_t bits = b.u64();
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}
std::int64_t extreme_int(Bytes& b) {
  static const std::vector<std::int64_t> v = {0,
                                              -1,
                                              1,
                                              2,
                                              7,
                                              8,
                                              9,
                                              99,
                                              -9,
                                              std::numeric_limits<std::int64_t>::max(),
                                              std::numeric_limits<std::int64_t>::min(),
                                              std::int64_t{1} << 32,
                                              std::int64_t{8} << 6,
                                              1000000000000LL};
  const std::uint8_t k = b.byte();
  if (k < 200) return v[k % v.size()];
  return static_cast<std::int64_t>(b.u64());
}

struct DsInfo {
  bool ok = false;
  int rank = 1;
  hsize_t dims[2] = {0, 0};
  bool integral = false;
};
DsInfo info(hid_t f, const std::string& name) {
  DsInfo i;
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) <= 0) return i;
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (d < 0) return i;
  const hid_t s = H5Dget_space(d), t = H5Dget_type(d);
  i.rank = H5Sget_simple_extent_ndims(s);
  if (i.rank == 1 || i.rank == 2) {
    H5Sget_simple_extent_dims(s, i.dims, nullptr);
    i.integral = H5Tget_class(t) == H5T_INTEGER;
    i.ok = i.dims[0] * std::max<hsize_t>(i.rank == 2 ? i.dims[1] : 1, 1) < (1u << 16);
  }
  H5Tclose(t);
  H5Sclose(s);
  H5Dclose(d);
  return i;
}
template <class T>
std::vector<T> values(hid_t f, const std::string& name, const DsInfo& i) {
  std::vector<T> v(i.dims[0] * (i.rank == 2 ? i.dims[1] : 1));
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (!v.empty())
    H5Dread(d, std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
            H5P_DEFAULT, v.data());
  H5Dclose(d);
  return v;
}

void edit_once(hid_t f, Bytes& b) {
  const std::uint8_t op = b.byte() % 11;
  const std::string& ds = b.pick(kDatasets);
  const DsInfo i = info(f, ds);
  const hsize_t w = i.rank == 2 ? i.dims[1] : 0;
  switch (op) {
    case 0:  // drop a dataset
      H5Ldelete(f, ds.c_str(), H5P_DEFAULT);
      break;
    case 1: {  // resize (rows -2 .. +3 or a huge declared extent)
      if (!i.ok) break;
      const std::uint8_t k = b.byte();
      hsize_t rows = k < 240 ? std::max<long long>(0, static_cast<long long>(i.dims[0]) + k % 6 - 2)
                             : (hsize_t{1} << (20 + k % 24));
      const bool huge = rows > (1u << 16);
      if (i.integral)
        put(f, ds.c_str(), values<std::int64_t>(f, ds, i), rows, w, H5T_STD_I64LE, huge);
      else
        put(f, ds.c_str(), values<double>(f, ds, i), rows, w, H5T_IEEE_F64LE, huge);
      break;
    }
    case 2: {  // reshape: another rank or width
      if (!i.ok) break;
      const hsize_t nw = b.byte() % 6;  // 0: 1-D
      if (i.integral)
        put(f, ds.c_str(), values<std::int64_t>(f, ds, i), i.dims[0], nw, H5T_STD_I64LE);
      else
        put(f, ds.c_str(), values<double>(f, ds, i), i.dims[0], nw, H5T_IEEE_F64LE);
      break;
    }
    case 3: {  // retype
      if (!i.ok) break;
      const std::vector<hid_t> types = {H5T_STD_I32LE,  H5T_STD_U64LE,  H5T_STD_I8LE,
                                        H5T_IEEE_F32LE, H5T_IEEE_F64BE, H5T_STD_I64BE};
      const hid_t t = b.pick(types);
      if (i.integral)
        put(f, ds.c_str(), values<std::int64_t>(f, ds, i), i.dims[0], w, t);
      else
        put(f, ds.c_str(), values<double>(f, ds, i), i.dims[0], w, t);
      if (b.byte() % 4 == 0) {  // or a string dataset
        H5Ldelete(f, ds.c_str(), H5P_DEFAULT);
        const hid_t st = H5Tcopy(H5T_C_S1);
        H5Tset_size(st, 4);
        const hsize_t dims[1] = {std::max<hsize_t>(i.dims[0], 1)};
        const hid_t s = H5Screate_simple(1, dims, nullptr);
        const hid_t d = H5Dcreate2(f, ds.c_str(), st, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        std::vector<char> data(4 * dims[0], 'x');
        H5Dwrite(d, st, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
        H5Dclose(d);
        H5Sclose(s);
        H5Tclose(st);
      }
      break;
    }
    case 4:
    case 5: {  // one extreme value
      if (!i.ok || i.dims[0] == 0) break;
      const std::size_t at = b.byte();
      if (i.integral) {
        auto v = values<std::int64_t>(f, ds, i);
        if (!v.empty()) v[at % v.size()] = extreme_int(b);
        put(f, ds.c_str(), v, i.dims[0], w, H5T_STD_I64LE);
      } else {
        auto v = values<double>(f, ds, i);
        if (!v.empty()) v[at % v.size()] = extreme_double(b);
        put(f, ds.c_str(), v, i.dims[0], w, H5T_IEEE_F64LE);
      }
      break;
    }
    case 6: {  // drop an attribute
      const auto& [obj, name] = b.pick(kAttributes);
      const hid_t o = H5Oopen(f, obj.c_str(), H5P_DEFAULT);
      if (o >= 0) H5Adelete(o, name.c_str()), H5Oclose(o);
      break;
    }
    case 7:
    case 8: {  // rewrite an attribute with another type or value
      const auto& [obj, name] = b.pick(kAttributes);
      const hid_t o = H5Oopen(f, obj.c_str(), H5P_DEFAULT);
      if (o < 0) break;
      switch (b.byte() % 6) {
        case 0:
          attr_ll(o, name.c_str(), extreme_int(b));
          break;
        case 1:
          attr_d(o, name.c_str(), extreme_double(b));
          break;
        case 2:
          attr_string(o, name.c_str(), b.text(40));
          break;
        case 3:
          attr_vlen_string(o, name.c_str(), b.text(40));
          break;
        case 4:
          attr_num<double>(o, name.c_str(), std::vector<double>(b.byte() % 8, extreme_double(b)),
                           H5T_IEEE_F64LE, false);
          break;
        default: {  // a lines attribute with another count of lines
          std::string s;
          for (int k = b.byte() % 5; k > 0; --k) s += "floor\n";
          attr_string(o, name.c_str(), s);
        }
      }
      H5Oclose(o);
      break;
    }
    case 9: {  // a dataset where a group is, or a group where a dataset is
      if (b.byte() % 2) {
        const std::string& g = b.pick(kGroups);
        H5Ldelete(f, g.c_str(), H5P_DEFAULT);
        putd(f, g.c_str(), {1.0}, 3, 0);
      } else {
        H5Ldelete(f, ds.c_str(), H5P_DEFAULT);
        H5Gclose(H5Gcreate2(f, ds.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      }
      break;
    }
    default: {  // a 3-D or scalar dataset
      H5Ldelete(f, ds.c_str(), H5P_DEFAULT);
      const hsize_t dims[3] = {2, 2, 2};
      const hid_t s = b.byte() % 2 ? H5Screate(H5S_SCALAR) : H5Screate_simple(3, dims, nullptr);
      const hid_t d =
          H5Dcreate2(f, ds.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dclose(d);
      H5Sclose(s);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string stem = "/dev/shm/seeddem_fuzz_ckpt_" + std::to_string(::getpid());
  g_base[0] = stem + "_spheres.h5";
  g_base[1] = stem + "_clumps.h5";
  g_work = stem + "_work.h5";
  std::atexit([] {
    for (const std::string& p : {g_base[0], g_base[1], g_work}) std::remove(p.c_str());
  });
  for (int s = 0; s < 2; ++s) {
    write_base(g_base[s], s == 1);
    try {
      seeddem::validate_checkpoint_file(g_base[s]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fuzz_checkpoint: the base checkpoint is refused: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, size);
  const int base = b.byte() % 2;
  std::error_code ec;
  fs::copy_file(g_base[base], g_work, fs::copy_options::overwrite_existing, ec);
  if (ec) std::abort();
  const hid_t f = H5Fopen(g_work.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) std::abort();
  for (int k = 0; k < 8 && !b.empty(); ++k) edit_once(f, b);
  H5Fclose(f);
  H5Eclear2(H5E_DEFAULT);
  try {
    seeddem::validate_checkpoint_file(g_work);
  } catch (const seeddem::CheckpointInvalid&) {
    // a refusal: correct
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_checkpoint: not a CheckpointInvalid: %s\n", e.what());
    std::abort();
  }
  return 0;
}
