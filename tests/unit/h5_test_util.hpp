#pragma once
// HDF5 C API read-back helpers for the output tests (results.h5 and
// checkpoints are read directly, not through our own reader, so a layout
// bug cannot cancel itself out).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace seeddem::test {

// An empty folder of its own for one test (prefix, test name, process id).
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  (prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string attr_string(hid_t loc, const char* name) {
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t t = H5Aget_type(a);
  std::string v(H5Tget_size(t), '\0');
  EXPECT_GE(H5Aread(a, t, v.data()), 0);
  H5Tclose(t);
  H5Aclose(a);
  return v.substr(0, v.find('\0'));
}

template <class T>
std::vector<T> read_all(hid_t loc, const char* name, hid_t type, hsize_t* dims = nullptr) {
  const hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t s = H5Dget_space(d);
  hsize_t dd[2] = {0, 1};
  H5Sget_simple_extent_dims(s, dd, nullptr);
  if (H5Sget_simple_extent_ndims(s) == 1) dd[1] = 1;
  std::vector<T> v(dd[0] * dd[1]);
  if (!v.empty()) {
    EXPECT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  if (dims) dims[0] = dd[0], dims[1] = dd[1];
  H5Sclose(s);
  H5Dclose(d);
  return v;
}

}  // namespace seeddem::test
