// libFuzzer harness: bytes as a design-of-experiments CSV table (the file
// `seeddem doe fit|run|analyze` read: '#' header lines with "# factor"
// declarations, a header row, cells) through parse_doe_table, then every
// cell read as a number and the factors resolved, as the commands do. Only
// DoeInputError (exit 2 in the command line) is a correct refusal; any
// other exception aborts, as do crashes, sanitizer reports and hangs.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>

#include "analysis/doe_design.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    seeddem::analysis::DoeTable table = seeddem::analysis::parse_doe_table(in, "fuzz.csv");
    for (std::size_t r = 0; r < table.cells.size(); ++r)
      for (const std::string& c : table.columns) {
        try {
          (void)table.number(r, c);
        } catch (const seeddem::analysis::DoeInputError&) {
        }
      }
    const auto factors = seeddem::analysis::resolve_factors(table, {});
    (void)seeddem::analysis::coded_factor_matrix(table, factors);
    std::ostringstream out;
    seeddem::analysis::write_doe_table(table, out);
  } catch (const seeddem::analysis::DoeInputError&) {
    // refused with exit 2: fine
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_doe_table: not a DoeInputError (the CLI would exit 1): %s\n",
                 e.what());
    std::abort();
  }
  return 0;
}
