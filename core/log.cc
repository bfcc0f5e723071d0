#include "core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <stdexcept>

namespace occloop {
namespace {
std::shared_ptr<spdlog::logger>& Instance() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = std::make_shared<spdlog::logger>("occloop", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    l->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    l->set_level(spdlog::level::info);
    return l;
  }();
  return logger;
}
}  // namespace

spdlog::logger& Log() { return *Instance(); }

void SetLogSinks(std::vector<spdlog::sink_ptr> sinks) {
  auto& l = Instance();
  l->sinks() = std::move(sinks);
}

void SetLogLevel(const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw std::invalid_argument("log level must be one of trace, debug, info, warn, error, off; got '" + level + "'");
  }
  Instance()->set_level(lvl);
}

}  // namespace occloop
