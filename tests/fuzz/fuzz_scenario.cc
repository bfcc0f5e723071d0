// A scenario YAML (scenarios/README.md) through LoadScenario: any bytes give
// a ScenarioSpec or an InputError, never a crash, hang or leak.
#include "core/error.h"
#include "scenarios/scenario.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = occloop::fuzz::Scratch() + "/scenario.yaml";
  occloop::fuzz::WriteBytes(path, data, size);
  try {
    occloop::LoadScenario(path);
  } catch (const occloop::InputError&) {
  }
  return 0;
}
