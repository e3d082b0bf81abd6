#pragma once
// results.xdmf: an XDMF 2 description of results.h5's particle snapshots
// (a temporal collection of Polyvertex grids whose geometry and attributes
// point into /snapshots/step_*/), so ParaView opens the HDF5 results
// directly (File > Open results.xdmf, "XDMF Reader"), with every snapshot's
// time (issue 25). Plain text: no HDF5 headers here.
#include <string>
#include <vector>

namespace seeddem {

struct XdmfSnapshot {
  std::string group;  // "step_0000001745" (below /snapshots)
  double time = 0;    // s
  long long particles = 0;
};

// The XDMF text for `h5_name` (the results file's name, relative to the
// .xdmf's folder). `shaped`: the snapshots also hold orientation (w, x, y,
// z), angular_momentum and shape.
std::string xdmf_index_text(const std::string& h5_name, const std::vector<XdmfSnapshot>& snaps,
                            bool shaped);

// Writes it to `path` through a temporary name (a reader never sees half).
// Throws OutputError.
void write_xdmf_index(const std::string& path, const std::string& h5_name,
                      const std::vector<XdmfSnapshot>& snaps, bool shaped);

}  // namespace seeddem
