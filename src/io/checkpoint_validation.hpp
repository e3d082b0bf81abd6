#pragma once
// The restart's gatekeeper: checks every attribute and dataset of a
// checkpoint that the restart reads (read_checkpoint_header, read_checkpoint,
// restore_run, the scenes' load_state) before any of it is loaded, so that a
// damaged or hand-edited checkpoint is refused with exit code 2 and a
// message naming the file and the dataset, never read past its end or used
// as an index (issue 23). What is checked: docs/output.md, "Checkpoint
// validation". <hdf5.h> stays in the .cpp.
#include <mpi.h>

#include <stdexcept>
#include <string>

namespace seeddem {

// The checkpoint layout; a checkpoint with another layout is refused.
inline constexpr int kCheckpointLayout = 1;

// A checkpoint that cannot be continued: what() is
// "invalid checkpoint PATH: DATASET: what is wrong[; ...]".
class CheckpointInvalid : public std::runtime_error {
 public:
  explicit CheckpointInvalid(const std::string& what) : std::runtime_error(what) {}
};

// Serial (no MPI-IO: the file is opened with HDF5's default driver): checks
// `path` and throws CheckpointInvalid listing the problems found (the first
// few; checks that depend on a broken dataset are skipped). Nothing but
// CheckpointInvalid leaves it for any file content (HDF5 failures included).
void validate_checkpoint_file(const std::string& path);

// Collective over `comm`: rank 0 runs validate_checkpoint_file, every rank
// then throws the same CheckpointInvalid (or none), so no rank goes on into
// a collective call the others have left.
void validate_checkpoint(MPI_Comm comm, const std::string& path);

}  // namespace seeddem
