// Shared by the fuzz targets: a private scratch folder in memory (/dev/shm)
// and writing the input there, since the parsers read files.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace occloop::fuzz {

inline const std::string& Scratch() {
  static const std::string dir = [] {
    const std::string d = "/dev/shm/occloop-fuzz-" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void WriteBytes(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace occloop::fuzz
