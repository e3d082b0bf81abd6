#pragma once
// Triangle meshes from STL files (ASCII or binary), read with VTK's
// vtkSTLReader. VTK headers stay in stl_reader.cpp.
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

struct TriangleSoup {
  std::vector<Vec3> a, b, c;  // vertices of each triangle
  std::size_t size() const { return a.size(); }
};

// A file that is not a usable STL (the scene reports it at the wall's
// `file` key, exit 2); any other exception from read_stl is a bug.
class StlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws StlError naming the file if it is unreadable, malformed, has a
// non-finite vertex or holds no non-degenerate triangle.
TriangleSoup read_stl(const std::string& path, double scale = 1.0);

}  // namespace seeddem
