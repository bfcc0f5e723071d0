// occloop: closed-loop evaluation of vision-centric 3D occupancy world models.
#include <malloc.h>
#include <signal.h>

#include <cstdlib>
#include <exception>
#include <iostream>

#include "apps/command_registry.h"
#include "core/error.h"
#include "core/log.h"

namespace occloop::apps {
std::map<std::string, CommandFactory>& CommandRegistry() {
  static std::map<std::string, CommandFactory> registry;
  return registry;
}
}  // namespace occloop::apps

int main(int argc, char** argv) {
  if (std::getenv("SUMO_HOME") == nullptr) setenv("SUMO_HOME", "/usr/share/sumo", 0);
  // libtorch allocates and frees tensors of a few MiB at every layer; with
  // glibc's defaults each is a fresh mmap whose pages fault in again (a
  // quarter of a training step's time was in the kernel's page-fault path).
  // Served from the heap and kept there (the same settings given as
  // MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_), fine-tuning `small` on
  // one scene of the default export ran at 1.31 instead of 0.58 samples/s.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // glibc's largest
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  // A file-size limit (RLIMIT_FSIZE, ulimit -f) would kill occloop with
  // SIGXFSZ in the middle of a write; ignored, the write fails with EFBIG
  // instead, which occloop reports like a full disk (ENOSPC): one line naming
  // the file, and no half-written result (core/io.h writes atomically).
  signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"occloop: closed-loop evaluation harness for 3D occupancy world models (PreWorld)"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")->capture_default_str();
  int exit_code = 0;
  for (auto& [name, factory] : occloop::apps::CommandRegistry()) factory(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const occloop::InputError& e) {
    std::cerr << "occloop: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "occloop: error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
