// Data-parallel training over processes (model/README.md "Data-parallel
// training"): where a rank finds the others. Plain C++; the process group
// itself (libtorch's c10d, Gloo over TCP) lives in the torch backend
// (model/data_parallel.h).
//
// The launch contract is torchrun's: MASTER_ADDR, MASTER_PORT, RANK,
// WORLD_SIZE (LOCAL_RANK is read and ignored: CPU only). Under srun without
// them, SLURM_PROCID and SLURM_NTASKS stand for RANK and WORLD_SIZE
// (MASTER_ADDR must still be exported; MASTER_PORT defaults to 29500).
#pragma once

#include <string>

namespace occloop::model {

struct DistributedOptions {
  int rank = 0;
  int world_size = 1;         ///< 1: a single process, no process group
  std::string master_addr;    ///< rank 0's host (its TCPStore listens there)
  int master_port = 0;
  /// How long a collective (and the rendezvous) waits for a missing rank
  /// before the job fails with one error line.
  double timeout_s = 60.0;

  bool enabled() const { return world_size > 1; }
  /// @throws std::invalid_argument naming the field.
  void Validate() const;
};

inline constexpr int kDefaultMasterPort = 29500;

/// The options from the environment (the variables above); world_size 1 when
/// neither WORLD_SIZE nor SLURM_NTASKS is set.
/// @throws InputError naming the variable for a missing or malformed one.
DistributedOptions DistributedOptionsFromEnv(double timeout_s);

}  // namespace occloop::model
