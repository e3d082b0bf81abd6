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
  long long contacts = -1;  // rows of its /contacts group (-1: none written)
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

// contacts.xdmf: the snapshots' contact groups (output.contacts) as a
// temporal collection of Polyline grids, one segment per contact between
// the two centres, with the cell arrays id (2), force, normal_force and
// overlap: a force network in ParaView (Tube, coloured by normal_force).
// Snapshots without contacts are left out (an empty grid is not valid XDMF).
std::string xdmf_contacts_text(const std::string& h5_name, const std::vector<XdmfSnapshot>& snaps);
void write_xdmf_contacts(const std::string& path, const std::string& h5_name,
                         const std::vector<XdmfSnapshot>& snaps);

}  // namespace seeddem
