#pragma once
// The ParaView series: at every VTK snapshot each rank writes its owned
// particles as one .vtu piece (points with point arrays), rank 0 writes the
// .pvtu that joins the pieces, the walls at their pose as a .vtp, and
// rewrites series.pvd (atomically) listing every snapshot so far. ParaView
// opens series.pvd in one step: block 0 the particles, block 1 the walls,
// with the simulated time as its time axis; a multi-sphere scene adds block
// 2, the sub-spheres. Layout: docs/output.md.
//
// VTK headers stay in the .cpp (the library is linked PRIVATE into seeddem_io).
#include <mpi.h>

#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "io/hdf5_output.hpp"
#include "io/output_error.hpp"

namespace seeddem {

class VtkSeries {
 public:
  // `out_dir` holds series.pvd and the vtk/ folder; `fields` is a subset of
  // kVtkFields (io/output_plan.hpp); `domain` sizes the drawn patch of
  // infinite planes.
  VtkSeries(MPI_Comm comm, std::string out_dir, std::vector<std::string> fields,
            const DomainBox& domain);
  // Collective: one snapshot of `sim` at its current step and time.
  void write(const Simulation& sim);
  // The series entries (step, time pairs, flattened) for a checkpoint, and
  // their restoration on restart (entries after `up_to_step` dropped; the
  // .pvd is rewritten at the next write).
  std::vector<double> entries() const;
  void restore(const std::vector<double>& entries, long long up_to_step);
  const OutputCost& cost() const { return cost_; }
  std::string pvd_path() const { return out_dir_ + "/series.pvd"; }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::string out_dir_;
  std::vector<std::string> fields_;
  DomainBox domain_;
  std::vector<std::pair<long long, double>> entries_;
  bool sub_spheres_ = false;  // multi-sphere scene: part 2 holds the sub-spheres
  OutputCost cost_;
  void write_pvd() const;
};

}  // namespace seeddem
