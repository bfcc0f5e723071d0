#include "runner/worker.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "core/log.h"
#include "core/time_base.h"
#include "model/registry.h"
#include "runner/episode.h"
#include "runner/model_fault.h"
#include "runner/results.h"
#include "scenarios/scenario.h"

namespace occloop {

namespace {

void WriteAll(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("worker: cannot write its reply: ") + std::strerror(errno));
    }
    done += static_cast<size_t>(n);
  }
}

/// Reads one line (without the newline); false at end of input.
bool ReadLine(int fd, std::string* buffer, std::string* line) {
  while (true) {
    const size_t nl = buffer->find('\n');
    if (nl != std::string::npos) {
      *line = buffer->substr(0, nl);
      buffer->erase(0, nl + 1);
      return true;
    }
    char chunk[256];
    const ssize_t n = ::read(fd, chunk, sizeof(chunk));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("worker: cannot read its input: ") + std::strerror(errno));
    }
    if (n == 0) return false;
    buffer->append(chunk, static_cast<size_t>(n));
  }
}

}  // namespace

int ServeWorker(const WorkerOptions& options, int in_fd, int out_fd) {
  ValidatePlannerName(options.planner);
  LoopOptions loop = options.loop;
  loop.planner = options.planner;
  loop.Resolve();
  const Suite suite = LoadSuite(options.suite_file);
  std::unique_ptr<model::WorldModel> model;
  if (loop.uses_model()) {
    const auto t0 = std::chrono::steady_clock::now();
    model = model::LoadModel(loop.model_spec, loop.model_threads);
    Log().info("worker {}: loaded {} ({} history frames) in {:.0f} ms", ::getpid(), model->Name(),
               model->HistoryFrames(), 1e3 * SecondsSince(t0));
  }
  const char* crash_run = std::getenv(kCrashTestHookEnv);
  const char* hang_run = std::getenv(kHangTestHookEnv);
  std::string buffer, line;
  while (ReadLine(in_fd, &buffer, &line)) {
    if (line.empty()) continue;
    char* end = nullptr;
    const long index = std::strtol(line.c_str(), &end, 10);
    if (end == line.c_str() || *end != '\0' || index < 0 || index >= static_cast<long>(suite.entries.size())) {
      throw std::invalid_argument("worker: bad request \"" + line + "\" (expected a suite index in [0, " +
                                  std::to_string(suite.entries.size()) + "))");
    }
    const SuiteEntry& entry = suite.entries[static_cast<size_t>(index)];
    EpisodeOptions episode;
    episode.id = RunIdentity::FromEntry(entry, static_cast<int>(index), options.planner);
    episode.run_dir = RunDir(options.out_dir, episode.id.run_id);
    episode.cache_dir = options.cache_dir;
    episode.loop = loop;
    episode.model = model.get();
    WriteAll(out_fd, std::to_string(index) + " start\n");
    if (crash_run != nullptr && episode.id.run_id == crash_run) {
      Log().error("{} is set to {}: aborting on purpose", kCrashTestHookEnv, crash_run);
      std::abort();
    }
    if (hang_run != nullptr && episode.id.run_id == hang_run) {
      Log().error("worker {}: {} is set to {}: hanging on purpose", ::getpid(), kHangTestHookEnv, hang_run);
      while (true) ::pause();
    }
    Log().info("worker {}: running {} ({})", ::getpid(), episode.id.run_id, options.planner);
    const EpisodeResult result = RunEpisode(episode);
    WriteAll(out_fd, std::to_string(index) + (result.ok ? " ok\n" : " failed\n"));
  }
  return 0;
}

int ServeWorkerOnStdio(const WorkerOptions& options) {
  std::fflush(stdout);
  const int request_fd = ::fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 3);
  const int reply_fd = ::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3);
  if (request_fd < 0 || reply_fd < 0) throw std::runtime_error(std::string("worker: cannot move its pipes: ") + std::strerror(errno));
  ::dup2(STDERR_FILENO, STDOUT_FILENO);
  const int null_fd = ::open("/dev/null", O_RDONLY);
  if (null_fd >= 0) {
    ::dup2(null_fd, STDIN_FILENO);
    ::close(null_fd);
  }
  int rc = 0;
  try {
    rc = ServeWorker(options, request_fd, reply_fd);
  } catch (...) {
    ::close(request_fd);
    ::close(reply_fd);
    throw;
  }
  ::close(request_fd);
  ::close(reply_fd);
  return rc;
}

}  // namespace occloop
