// Small file IO: whole-file reads, atomic writes (write, fsync, rename) so a
// killed run never leaves a half-written result, and JSON with errors that
// name the file.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <system_error>

namespace occloop {

/// @throws InputError if the file cannot be read.
std::string ReadFileToString(const std::string& path);
/// Writes to path.tmp.<pid>, fsyncs, renames over path, fsyncs the directory.
/// @throws std::runtime_error on an IO failure (message names the path and errno).
void WriteFileAtomic(const std::string& path, const std::string& contents);

/// @throws InputError naming the file and the parse position.
nlohmann::json ReadJsonFile(const std::string& path);
/// Pretty-printed (2 spaces), keys in insertion order of the json object, trailing newline.
void WriteJsonFileAtomic(const std::string& path, const nlohmann::json& j);

/// Typed access into a JSON object with InputErrors naming file and key.
/// @throws InputError when missing or of the wrong type.
template <class T>
T JsonGet(const nlohmann::json& j, const std::string& key, const std::string& file) ;

/// mkdir -p. @throws std::runtime_error on failure.
void MakeDirs(const std::string& path);
/// Never throw: a path the system cannot even look up (too long, a loop of
/// links, no permission) is not there.
bool FileExists(const std::string& path);
inline bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

}  // namespace occloop

// ---- template implementation ----
#include "core/error.h"

namespace occloop {
template <class T>
T JsonGet(const nlohmann::json& j, const std::string& key, const std::string& file) {
  if (!j.is_object()) throw InputError(file, key, "expected a JSON object around this key");
  auto it = j.find(key);
  if (it == j.end()) throw InputError(file, key, "missing key");
  try {
    return it->template get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, key, std::string("wrong type: ") + e.what());
  }
}
}  // namespace occloop
