#include "core/io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace occloop {
namespace {

TEST(Io, AtomicWriteAndJsonErrors) {
  const std::string dir = ::testing::TempDir() + "/occloop_io_test";
  std::filesystem::remove_all(dir);
  const std::string path = dir + "/sub/x.json";
  WriteJsonFileAtomic(path, nlohmann::json{{"a", 1}});
  EXPECT_EQ(ReadJsonFile(path)["a"], 1);
  for (const auto& e : std::filesystem::directory_iterator(dir + "/sub")) {
    EXPECT_EQ(e.path().filename(), "x.json") << "temporary file left behind";
  }
  WriteFileAtomic(dir + "/broken.json", "{\"a\": ");
  try {
    ReadJsonFile(dir + "/broken.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json: malformed JSON"), std::string::npos) << e.what();
  }
  const nlohmann::json j = {{"n", "x"}};
  EXPECT_THROW(JsonGet<int>(j, "n", "f.json"), InputError);
  EXPECT_THROW(JsonGet<int>(j, "m", "f.json"), InputError);
}

}  // namespace
}  // namespace occloop

namespace occloop {
namespace {

// Found by fuzz_nuscenes_tables: a number beyond a double's range.
TEST(Io, JsonNumberOverflowIsAnInputError) {
  const std::string path = ::testing::TempDir() + "/occloop_io_overflow.json";
  std::ofstream(path) << "{\"x\": 1e99999}";
  try {
    ReadJsonFile(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace occloop
