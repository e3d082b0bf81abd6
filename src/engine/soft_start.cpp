#include "engine/soft_start.hpp"

#include "engine/simulation.hpp"

namespace seeddem {

void SoftStartFix::end_of_step(Simulation& sim) {
  if (!active) return;
  Particles& p = sim.particles;
  const double v2max = vmax_ * vmax_;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const double v2 = p.v[i].squaredNorm();
    if (v2 > v2max) {
      p.v[i] *= vmax_ / std::sqrt(v2);
      ++capped;
    }
    const double wr = p.omega[i].norm() * p.radius[i];
    if (wr > vmax_) p.omega[i] *= vmax_ / wr;
  }
}

}  // namespace seeddem
