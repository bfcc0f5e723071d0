// Shared helpers for the test suites.
#pragma once

#include <string>

namespace occloop::testing {

/// While alive, warnings logged by library code do not fail the test.
class ExpectWarnings {
 public:
  ExpectWarnings();
  ~ExpectWarnings();
  ExpectWarnings(const ExpectWarnings&) = delete;
  ExpectWarnings& operator=(const ExpectWarnings&) = delete;
};

inline std::string SourceDir() { return OCCLOOP_SOURCE_DIR; }
inline std::string TestDataDir() { return OCCLOOP_TEST_DATA_DIR; }
inline std::string BinaryDir() { return OCCLOOP_BINARY_DIR; }

}  // namespace occloop::testing
