#include "core/cache_entry.h"

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include "core/hash.h"
#include "core/io.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
constexpr const char* kManifest = "MANIFEST.fnv1a";

std::string ManifestText(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().filename() != kManifest) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  std::string text;
  for (const std::string& n : names) text += Hex64(Fnv1a64(ReadFileToString(dir + "/" + n))) + " " + n + "\n";
  return text;
}

}  // namespace

void WriteFileChecksum(const std::string& path) {
  WriteFileAtomic(path + ".fnv1a", Hex64(Fnv1a64(ReadFileToString(path))) + "\n");
}

bool FileChecksumMatches(const std::string& path) {
  if (!FileExists(path) || !FileExists(path + ".fnv1a")) return false;
  try {
    return ReadFileToString(path + ".fnv1a") == Hex64(Fnv1a64(ReadFileToString(path))) + "\n";
  } catch (const std::exception&) {
    return false;
  }
}

void WriteFolderManifest(const std::string& dir) { WriteFileAtomic(dir + "/" + kManifest, ManifestText(dir)); }

bool FolderManifestMatches(const std::string& dir) {
  const std::string manifest = dir + "/" + kManifest;
  if (!FileExists(manifest)) return false;
  try {
    return ReadFileToString(manifest) == ManifestText(dir);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace occloop
