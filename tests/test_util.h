// Shared helpers for the test suites.
#pragma once

#include <gtest/gtest.h>
#include <sys/types.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace occloop::testing {

/// While alive, warnings logged by library code do not fail the test.
class ExpectWarnings {
 public:
  ExpectWarnings();
  ~ExpectWarnings();
  ExpectWarnings(const ExpectWarnings&) = delete;
  ExpectWarnings& operator=(const ExpectWarnings&) = delete;
};

/// Starts `binary` with `args` (fork + execv), its stdout and stderr to
/// `log_file`, with `env` added to its environment; with new_group the child
/// leads its own process group (so a test can kill it and its children).
pid_t StartProcess(const std::string& binary, const std::vector<std::string>& args, const std::string& log_file,
                   const std::vector<std::pair<std::string, std::string>>& env = {}, bool new_group = false);

/// Waits for `pid`: its exit status, or 128 + the signal that ended it.
int WaitProcess(pid_t pid);

/// Removes `dir` with all it holds and creates it again, empty (and its
/// parents); returns `dir`.
std::string EmptyDir(const std::string& dir);

/// The fixture of a suite whose tests share the folder Dir(), emptied once
/// before the suite's first test:
///   class RunnerLoopTest : public testing::SuiteWithEmptyDir<BaseDir> {};
template <std::string (*Dir)()>
class SuiteWithEmptyDir : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { EmptyDir(Dir()); }
};

/// The exception of type E that `run()` throws, or std::nullopt when it
/// returns normally (an exception of another type passes through).
template <typename E, typename Fn>
std::optional<E> ThrownBy(Fn&& run) {
  try {
    run();
  } catch (const E& e) {
    return e;
  }
  return std::nullopt;
}

/// The what() of the E that `run()` throws; "" when it returns normally.
template <typename E, typename Fn>
std::string MessageThrownBy(Fn&& run) {
  const std::optional<E> e = ThrownBy<E>(std::forward<Fn>(run));
  return e ? e->what() : "";
}

inline std::string SourceDir() { return OCCLOOP_SOURCE_DIR; }
inline std::string TestDataDir() { return OCCLOOP_TEST_DATA_DIR; }
inline std::string BinaryDir() { return OCCLOOP_BINARY_DIR; }

/// scenarios/suites/smoke.yaml in the source tree: the suite the end-to-end
/// tests run.
inline std::string SmokeSuite() { return SourceDir() + "/scenarios/suites/smoke.yaml"; }
/// scenarios/smoke/<name>.yaml in the source tree, one scenario of that suite
/// ("hard_braking_lead").
inline std::string SmokeScenario(const std::string& name) { return SourceDir() + "/scenarios/smoke/" + name + ".yaml"; }

}  // namespace occloop::testing
