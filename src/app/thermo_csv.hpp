#pragma once
// thermo.csv: one row per thermo sample (time, kinetic energy, contacts,
// largest overlap ratio, mean height, each wall's force). Written as the
// run goes (rank 0: the header and any restored rows at the start, then a
// line per sample, flushed), so a long run can be watched with `tail -f`
// and a stopped or killed run keeps its rows (issue 25); rewritten whole,
// through a temporary name, when the run ends.
#include <string>
#include <vector>

namespace seeddem {

struct ThermoSample;

std::string thermo_csv_header(const std::vector<std::string>& wall_names);
std::string thermo_csv_row(const ThermoSample& t);

class ThermoCsvLive {
 public:
  // Starts `path` with the header and the samples so far (a restart's).
  // Returns false (and writes nothing more) if the file cannot be written.
  bool open(const std::string& path, const std::vector<std::string>& wall_names,
            const std::vector<ThermoSample>& so_far);
  // Appends one row: opens, writes, closes (no file is held open between
  // samples, so a file system can be remounted or unmounted in between);
  // after a failed write it stops (the run's own output checks report a
  // full disk; the final thermo.csv is rewritten).
  void append(const ThermoSample& t);
  bool is_open() const { return ok_; }

 private:
  std::string path_;
  bool ok_ = false;
};

}  // namespace seeddem
