// Test entry point. Installs a log sink that turns any unexpected warning or
// error from library code into a test failure (MuJoCo's habit). A test that
// expects a warning wraps the code in occloop::testing::ExpectWarnings.
#include <gtest/gtest.h>
#include <spdlog/sinks/base_sink.h>

#include <mutex>

#include "core/log.h"
#include "tests/test_util.h"

namespace occloop::testing {
namespace {
int g_expected_warnings = 0;
std::mutex g_mutex;

class FailOnWarningSink final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (msg.level < spdlog::level::warn) return;
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_expected_warnings > 0) return;
    ADD_FAILURE() << "unexpected log message at level " << spdlog::level::to_string_view(msg.level).data() << ": "
                  << std::string(msg.payload.data(), msg.payload.size());
  }
  void flush_() override {}
};
}  // namespace

ExpectWarnings::ExpectWarnings() {
  std::lock_guard<std::mutex> lock(g_mutex);
  ++g_expected_warnings;
}
ExpectWarnings::~ExpectWarnings() {
  std::lock_guard<std::mutex> lock(g_mutex);
  --g_expected_warnings;
}

}  // namespace occloop::testing

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  occloop::SetLogSinks({std::make_shared<occloop::testing::FailOnWarningSink>()});
  occloop::SetLogLevel("info");
  return RUN_ALL_TESTS();
}
