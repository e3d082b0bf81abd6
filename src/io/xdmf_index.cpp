#include "io/xdmf_index.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/output_error.hpp"

namespace seeddem {

namespace {
struct Field {
  const char* name;
  int width;         // components
  const char* kind;  // XDMF AttributeType
  const char* type;  // XDMF NumberType
  int precision;     // bytes
};
// The datasets ResultsFile::write_snapshot writes (hdf5_output.cpp).
constexpr Field kFields[] = {
    {"id", 1, "Scalar", "Int", 8},         {"material", 1, "Scalar", "Int", 4},
    {"rank", 1, "Scalar", "Int", 4},       {"radius", 1, "Scalar", "Float", 8},
    {"velocity", 3, "Vector", "Float", 8}, {"angular_velocity", 3, "Vector", "Float", 8},
    {"force", 3, "Vector", "Float", 8}};
constexpr Field kShapedFields[] = {{"orientation", 4, "Matrix", "Float", 8},
                                   {"angular_momentum", 3, "Vector", "Float", 8},
                                   {"shape", 1, "Scalar", "Int", 4}};

void data_item(std::ostringstream& o, const std::string& h5, const XdmfSnapshot& s,
               const char* dataset, int width, const char* type, int precision) {
  o << "        <DataItem Dimensions=\"" << s.particles;
  if (width > 1) o << " " << width;
  o << "\" NumberType=\"" << type << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << h5
    << ":/snapshots/" << s.group << "/" << dataset << "</DataItem>\n";
}
}  // namespace

std::string xdmf_index_text(const std::string& h5_name, const std::vector<XdmfSnapshot>& snaps,
                            bool shaped) {
  std::ostringstream o;
  o.precision(17);
  o << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"2.0\">\n  <Domain>\n"
    << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfSnapshot& s : snaps) {
    if (s.particles <= 0) continue;  // an empty grid is not valid XDMF
    o << "     <Grid Name=\"" << s.group << "\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << s.time << "\"/>\n"
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << s.particles
      << "\" NodesPerElement=\"1\"/>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n";
    data_item(o, h5_name, s, "position", 3, "Float", 8);
    o << "      </Geometry>\n";
    auto attribute = [&](const Field& f) {
      o << "      <Attribute Name=\"" << f.name << "\" AttributeType=\"" << f.kind
        << "\" Center=\"Node\">\n";
      data_item(o, h5_name, s, f.name, f.width, f.type, f.precision);
      o << "      </Attribute>\n";
    };
    for (const Field& f : kFields) attribute(f);
    if (shaped)
      for (const Field& f : kShapedFields) attribute(f);
    o << "     </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return o.str();
}

std::string xdmf_contacts_text(const std::string& h5_name, const std::vector<XdmfSnapshot>& snaps) {
  std::ostringstream o;
  o.precision(17);
  o << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"2.0\">\n  <Domain>\n"
    << "    <Grid Name=\"contacts\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  auto item = [&](const XdmfSnapshot& s, long long rows, const char* dataset, int width,
                  const char* type, int precision) {
    o << "        <DataItem Dimensions=\"" << rows;
    if (width > 1) o << " " << width;
    o << "\" NumberType=\"" << type << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
      << h5_name << ":/snapshots/" << s.group << "/contacts/" << dataset << "</DataItem>\n";
  };
  for (const XdmfSnapshot& s : snaps) {
    if (s.contacts <= 0) continue;
    o << "     <Grid Name=\"" << s.group << "\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << s.time << "\"/>\n"
      << "      <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << s.contacts
      << "\" NodesPerElement=\"2\">\n";
    item(s, s.contacts, "lines", 2, "Int", 8);
    o << "      </Topology>\n      <Geometry GeometryType=\"XYZ\">\n";
    item(s, 2 * s.contacts, "points", 3, "Float", 8);
    o << "      </Geometry>\n";
    const struct {
      const char* name;
      int width;
      const char* kind;
      const char* type;
      int precision;
    } cells[] = {{"id", 2, "Matrix", "Int", 8},
                 {"force", 3, "Vector", "Float", 8},
                 {"normal_force", 1, "Scalar", "Float", 8},
                 {"overlap", 1, "Scalar", "Float", 8}};
    for (const auto& c : cells) {
      o << "      <Attribute Name=\"" << c.name << "\" AttributeType=\"" << c.kind
        << "\" Center=\"Cell\">\n";
      item(s, s.contacts, c.name, c.width, c.type, c.precision);
      o << "      </Attribute>\n";
    }
    o << "     </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return o.str();
}

namespace {
void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    f.flush();
    if (!f) throw OutputError("cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw OutputError("cannot rename " + tmp + " to " + path + ": " + ec.message());
}
}  // namespace

void write_xdmf_contacts(const std::string& path, const std::string& h5_name,
                         const std::vector<XdmfSnapshot>& snaps) {
  write_atomically(path, xdmf_contacts_text(h5_name, snaps));
}

void write_xdmf_index(const std::string& path, const std::string& h5_name,
                      const std::vector<XdmfSnapshot>& snaps, bool shaped) {
  write_atomically(path, xdmf_index_text(h5_name, snaps, shaped));
}

}  // namespace seeddem
