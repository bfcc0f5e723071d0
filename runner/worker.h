// The worker side of a batch (runner/batch.h). A worker is a separate
// process (`occloop worker`, hidden) because libsumo is one simulation per
// process; it loads the suite once and runs entries one after another.
//
// Protocol, one line per message:
//   parent -> worker (worker's stdin):  "<suite index>\n"
//   worker -> parent (reply fd):        "<suite index> start\n" when the run begins,
//                                       "<suite index> ok\n" or "<suite index> failed\n"
//                                       after its result.json is on disk. The worker exits 0 when its
// input reaches end of file. Anything SUMO or the libraries print goes to the
// worker's stderr, never into the reply channel.
//
// Test hook (for the crash-handling tests; documented in tests/runner):
//   OCCLOOP_TEST_CRASH_RUN=<run id>  the worker calls std::abort() when it is
//   asked to run that run id, before writing anything for it.
//   OCCLOOP_TEST_HANG_RUN=<run id>   the worker sleeps forever instead (for
//   the episode-timeout test).
#pragma once

#include <string>

#include "runner/loop_options.h"

namespace occloop {

inline constexpr const char* kCrashTestHookEnv = "OCCLOOP_TEST_CRASH_RUN";
inline constexpr const char* kHangTestHookEnv = "OCCLOOP_TEST_HANG_RUN";

struct WorkerOptions {
  std::string suite_file;
  std::string planner;
  LoopOptions loop;  ///< perception, model (loaded once, before the first request), render size, video
  std::string out_dir;
  std::string cache_dir;
};

/// Loads the model (when loop.model_spec is set) once, then serves run requests from in_fd until end of file, replying on out_fd.
/// Returns 0 at end of input.
/// @throws InputError when the suite cannot be loaded; std::invalid_argument
///   for an unknown planner or an index outside the suite; std::runtime_error
///   when the reply channel fails.
int ServeWorker(const WorkerOptions& options, int in_fd, int out_fd);

/// ServeWorker on the process's standard descriptors, as a worker process
/// runs it (`occloop worker`, or a child forked by RunBatch): requests on
/// stdin, replies on the original stdout; both move to close-on-exec
/// descriptors, stdout becomes stderr (so SUMO's messages cannot corrupt the
/// protocol) and stdin /dev/null (so tools the scenario generation runs never
/// see them). Same return and exceptions as ServeWorker.
int ServeWorkerOnStdio(const WorkerOptions& options);

}  // namespace occloop
