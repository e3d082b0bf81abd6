#include "io/stl_reader.hpp"

#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace seeddem {

TriangleSoup read_stl(const std::string& path, double scale) {
  if (!std::filesystem::is_regular_file(path)) throw StlError(path + ": STL file not found");
  {
    // vtkSTLReader reads any bytes that do not start with "solid" as binary
    // STL and reports no error for garbage, so check the binary layout here:
    // 80-byte header, uint32 triangle count n, then exactly 50 n bytes.
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw StlError(path + ": cannot read the STL file");
    char head[84] = {};
    probe.read(head, sizeof head);
    const std::streamsize got = probe.gcount();
    const auto size = std::filesystem::file_size(path);
    std::uint32_t n = 0;
    if (got == 84) std::memcpy(&n, head + 80, 4);  // little-endian hosts only
    const bool binary = got == 84 && size == 84 + 50ull * n;
    std::size_t first = 0;
    while (first < static_cast<std::size_t>(got) &&
           std::isspace(static_cast<unsigned char>(head[first])))
      ++first;
    bool ascii = std::string(head + first, head + got).rfind("solid", 0) == 0;
    // vtkSTLReader picks ASCII or binary by itself from the share of non-text
    // bytes at the start, and as binary it allocates the header's triangle
    // count (up to 2^32) before reading: a 222-byte file starting with
    // "solid" and holding a few binary bytes made it allocate 6 GB (found by
    // tests/fuzz/fuzz_stl). A file that is not a valid binary layout must
    // therefore be plain text throughout, so VTK reads it as ASCII.
    if (ascii && !binary) {
      probe.clear();
      probe.seekg(0);
      char buf[1 << 16];
      while (ascii && probe) {
        probe.read(buf, sizeof buf);
        for (std::streamsize k = 0; k < probe.gcount(); ++k) {
          const unsigned char c = static_cast<unsigned char>(buf[k]);
          // vtksys::SystemTools::DetectFileType's notion of text: tab,
          // LF, CR and 0x20..0x7e (a form feed counts as binary).
          if (c >= 0x7f || (c < 0x20 && c != '\t' && c != '\n' && c != '\r')) {
            ascii = false;
            break;
          }
        }
      }
      if (!ascii)
        throw StlError(path +
                       ": malformed STL file (starts with 'solid' but holds binary "
                       "bytes, and its size is not 84 + 50 x the triangle count)");
    }
    if (!binary && !ascii)
      throw StlError(path +
                     ": malformed STL file (neither ASCII 'solid ...' nor binary with "
                     "84 + 50 x triangle-count bytes)");
  }
  vtkNew<vtkSTLReader> reader;
  reader->SetFileName(path.c_str());
  reader->MergingOff();
  reader->Update();
  if (reader->GetErrorCode() != 0) throw StlError(path + ": malformed STL file");
  vtkPolyData* poly = reader->GetOutput();
  TriangleSoup soup;
  vtkCellArray* polys = poly->GetPolys();
  if (!polys) throw StlError(path + ": STL file holds no triangles");
  vtkPoints* pts = poly->GetPoints();
  polys->InitTraversal();
  vtkIdType npts = 0;
  const vtkIdType* ids = nullptr;
  long long triangle = 0;  // 1-based, in file order
  while (polys->GetNextCell(npts, ids)) {
    if (npts != 3) continue;
    double q[3][3];
    for (int k = 0; k < 3; ++k) pts->GetPoint(ids[k], q[k]);
    const Vec3 a(q[0][0], q[0][1], q[0][2]), b(q[1][0], q[1][1], q[1][2]),
        c(q[2][0], q[2][1], q[2][2]);
    ++triangle;
    // NaN made the degenerate test below false and the facet was kept
    // (issue 23); 1e9 m bounds the cross product away from overflow.
    for (const Vec3* v : {&a, &b, &c})
      if (!v->allFinite() || (scale * *v).cwiseAbs().maxCoeff() > 1e9)
        throw StlError(path + ": triangle " + std::to_string(triangle) +
                       " has a vertex that is not finite or beyond 1e9 m");
    if ((b - a).cross(c - a).norm() <= 1e-30) continue;  // degenerate
    soup.a.push_back(scale * a);
    soup.b.push_back(scale * b);
    soup.c.push_back(scale * c);
  }
  if (soup.size() == 0) throw StlError(path + ": malformed STL file or no non-degenerate triangle");
  return soup;
}

}  // namespace seeddem
