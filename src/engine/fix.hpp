#pragma once
// A fix (LAMMPS vocabulary): code a scene adds to the step without the
// engine knowing the scene, e.g. the metering plate's suction force near its
// holes. post_force() runs on every rank after the contact forces, on the
// owned particles; end_of_step() after the final half kick. A scene without
// fixes pays nothing.
namespace seeddem {

class Simulation;

class Fix {
 public:
  virtual ~Fix() = default;
  virtual void post_force(Simulation&) {}
  virtual void end_of_step(Simulation&) {}
  // Insertion (LAMMPS's pre_exchange, e.g. a factory): when insertion_due()
  // is true on a step (on every rank alike), the engine rebuilds its lists
  // that step and calls insert() inside the rebuild, when every rank holds
  // only its owned particles (no ghosts) and before the migration, which
  // sends what was appended to its owners. Also called at setup().
  virtual bool insertion_due(const Simulation&) const { return false; }
  virtual void insert(Simulation&) {}
};

}  // namespace seeddem
