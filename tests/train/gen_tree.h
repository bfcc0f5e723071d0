// A small `occloop gen` export shared by the training tests (tests/train,
// tests/datasets/sample_source_test.cc), generated once per build folder and
// cached under BUILD/test_cache/ in a folder named by its parameters. A
// finished tree is moved into place atomically, so tests of other binaries
// running at the same time either see the whole tree or generate their own.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop::testing {

struct GenTree {
  std::string dir;      ///< dataset root
  std::string version;  ///< "v1.0-smoke"
};

/// The smoke suite (3 scenes) at 176x64 (the tiny config), 3 s per episode.
inline GenTree SmokeTree() {
  const std::string suite = SourceDir() + "/scenarios/suites/smoke.yaml";
  const std::string key = "smoke_176x64_3s";
  const std::string dir = BinaryDir() + "/test_cache/gen_" + key;
  GenTree t{dir, "v1.0-smoke"};
  if (FileExists(dir + "/" + t.version + "/scene.json")) return t;
  const std::string tmp = dir + ".tmp" + std::to_string(::getpid());
  std::filesystem::remove_all(tmp);
  MakeDirs(tmp);
  const std::string cmd = BinaryDir() + "/apps/occloop gen " + suite + " --out " + tmp +
                          " --resolution 176x64 --max-duration 3 -j 2 >" + tmp + ".log 2>&1";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("occloop gen failed: " + ReadFileToString(tmp + ".log"));
  std::error_code ec;
  std::filesystem::rename(tmp, dir, ec);  // fails when another process got there first: use theirs
  if (ec) std::filesystem::remove_all(tmp);
  std::filesystem::remove(tmp + ".log", ec);
  if (!FileExists(dir + "/" + t.version + "/scene.json")) throw std::runtime_error("no tree at " + dir);
  return t;
}

}  // namespace occloop::testing
