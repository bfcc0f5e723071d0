#include "model/distributed.h"

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

#include "core/error.h"

namespace occloop::model {

void DistributedOptions::Validate() const {
  if (world_size < 1) throw std::invalid_argument("DistributedOptions: world_size must be >= 1");
  if (rank < 0 || rank >= world_size) throw std::invalid_argument("DistributedOptions: rank must be in [0, world_size)");
  if (!enabled()) return;
  if (master_addr.empty()) throw std::invalid_argument("DistributedOptions: master_addr is empty");
  if (master_port < 1 || master_port > 65535) throw std::invalid_argument("DistributedOptions: master_port out of range");
  if (!(timeout_s > 0)) throw std::invalid_argument("DistributedOptions: timeout_s must be > 0");
}

namespace {

const char* Env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

int EnvInt(const char* name, const char* value, int lo, int hi) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  if (errno != 0 || end == value || *end != '\0' || v < lo || v > hi) {
    throw InputError("environment", name,
                     "'" + std::string(value) + "' is not an integer in [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

}  // namespace

DistributedOptions DistributedOptionsFromEnv(double timeout_s) {
  DistributedOptions d;
  d.timeout_s = timeout_s;
  const char* world = Env("WORLD_SIZE");
  const char* rank = Env("RANK");
  const char* world_var = "WORLD_SIZE";
  const char* rank_var = "RANK";
  if (!world && Env("SLURM_NTASKS")) {
    world = Env("SLURM_NTASKS");
    rank = Env("SLURM_PROCID");
    world_var = "SLURM_NTASKS";
    rank_var = "SLURM_PROCID";
  }
  if (!world) return d;
  d.world_size = EnvInt(world_var, world, 1, 1 << 16);
  if (d.world_size == 1) return d;
  if (!rank) throw InputError("environment", rank_var, "not set (" + std::string(world_var) + " is " + world + ")");
  d.rank = EnvInt(rank_var, rank, 0, d.world_size - 1);
  const char* addr = Env("MASTER_ADDR");
  if (!addr) throw InputError("environment", "MASTER_ADDR", "not set (" + std::string(world_var) + " is " + world + ")");
  d.master_addr = addr;
  const char* port = Env("MASTER_PORT");
  d.master_port = port ? EnvInt("MASTER_PORT", port, 1, 65535) : kDefaultMasterPort;
  return d;
}

}  // namespace occloop::model
