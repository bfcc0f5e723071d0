// A prediction folder entry (occ.npz when the first byte is even, traj.json
// when odd) through ReadDumpedPrediction, which never throws: bad files are
// SkipReasons.
#include <filesystem>

#include "openloop/prediction.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  if (size == 0) return 0;
  const std::string dir = occloop::fuzz::Scratch() + "/pred";
  const std::string token = "5a3b0000000000000000000000000000";
  fs::remove_all(dir);
  fs::create_directories(dir + "/" + token);
  occloop::fuzz::WriteBytes(dir + "/" + token + ((data[0] & 1) ? "/traj.json" : "/occ.npz"), data + 1, size - 1);
  occloop::openloop::ReadDumpedPrediction(dir, token);
  return 0;
}
