#include "app/thermo_csv.hpp"

#include <fstream>
#include <iomanip>
#include <sstream>

#include "scenes/scene.hpp"

namespace seeddem {

std::string thermo_csv_header(const std::vector<std::string>& wall_names) {
  std::ostringstream o;
  o << "time_s,kinetic_energy_J,contacts,max_overlap_ratio,mean_height_m";
  for (const std::string& w : wall_names)
    o << ",force_x_" << w << "_N,force_y_" << w << "_N,force_z_" << w << "_N";
  for (const std::string& w : wall_names)
    o << ",torque_x_" << w << "_Nm,torque_y_" << w << "_Nm,torque_z_" << w << "_Nm,power_" << w
      << "_W";
  o << "\n";
  return o.str();
}

std::string thermo_csv_row(const ThermoSample& t) {
  std::ostringstream o;
  o << std::setprecision(10) << t.time << "," << t.kinetic_energy << "," << t.contacts << ","
    << t.max_overlap_ratio << "," << t.mean_height;
  for (const Vec3& f : t.wall_force) o << "," << f.x() << "," << f.y() << "," << f.z();
  for (std::size_t w = 0; w < t.wall_torque.size(); ++w)
    o << "," << t.wall_torque[w].x() << "," << t.wall_torque[w].y() << "," << t.wall_torque[w].z()
      << "," << (w < t.wall_power.size() ? t.wall_power[w] : 0.0);
  o << "\n";
  return o.str();
}

bool ThermoCsvLive::open(const std::string& path, const std::vector<std::string>& wall_names,
                         const std::vector<ThermoSample>& so_far) {
  path_ = path;
  std::ofstream out(path, std::ios::trunc);
  out << thermo_csv_header(wall_names);
  for (const ThermoSample& t : so_far) out << thermo_csv_row(t);
  out.close();
  ok_ = !out.fail();
  return ok_;
}

void ThermoCsvLive::append(const ThermoSample& t) {
  if (!ok_) return;
  std::ofstream out(path_, std::ios::app);
  out << thermo_csv_row(t);
  out.close();
  ok_ = !out.fail();
}

}  // namespace seeddem
