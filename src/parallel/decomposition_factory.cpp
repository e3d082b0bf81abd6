// make_decomposition (decomposition.hpp): the one place that knows every
// decomposition, apart from their common interface (so the interface does
// not include its implementations).
#include <sstream>
#include <stdexcept>

#include "parallel/decomposition.hpp"
#include "parallel/rcb_decomposition.hpp"
#include "parallel/slab_decomposition.hpp"

namespace seeddem {

std::unique_ptr<Decomposition> make_decomposition(MPI_Comm comm, const DomainBox& box,
                                                  double min_width, const std::string& kind) {
  if (kind != "slab" && kind != "rcb")
    throw std::invalid_argument("unknown decomposition '" + kind + "' (slab or rcb)");
  int size = 1;
  MPI_Comm_size(comm, &size);
  for (int d = 0; d < 3; ++d)
    if (box.periodic[d] && box.hi[d] - box.lo[d] < 2.0 * min_width) {
      std::ostringstream o;
      o << "periodic axis "
        << "xyz"[d] << " is " << box.hi[d] - box.lo[d]
        << " m long, shorter than two ghost layers (2 x " << min_width
        << " m): a particle would meet its own image";
      throw std::invalid_argument(o.str());
    }
  if (size == 1) return std::make_unique<SerialDecomposition>(comm, box);
  if (kind == "rcb") return std::make_unique<RcbDecomposition>(comm, box);
  const double len = (box.hi - box.lo).maxCoeff();
  const int usable = std::max(1, static_cast<int>(len / min_width));
  if (size > usable) {
    std::ostringstream o;
    o << size << " ranks cannot tile the domain (longest side " << len
      << " m) with slabs at least one ghost layer (" << min_width
      << " m) thick; the largest usable rank count is " << usable;
    throw std::invalid_argument(o.str());
  }
  return std::make_unique<SlabDecomposition>(comm, box, min_width);
}

}  // namespace seeddem
