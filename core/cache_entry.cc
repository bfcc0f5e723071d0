#include "core/cache_entry.h"

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include "core/hash.h"
#include "core/io.h"
#include "core/log.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
constexpr const char* kManifest = "MANIFEST.fnv1a";

std::string ChecksumLine(const std::string& bytes) { return Hex64(Fnv1a64(bytes)) + "\n"; }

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

/// `content` is there; `checksum_file` should hold `expected()`.
template <class Expected>
CacheEntryState Compare(const std::string& checksum_file, Expected expected) {
  if (!FileExists(checksum_file)) return CacheEntryState::kUnverified;
  try {
    return ReadFileToString(checksum_file) == expected() ? CacheEntryState::kValid : CacheEntryState::kDamaged;
  } catch (const std::exception&) {
    return CacheEntryState::kDamaged;
  }
}

}  // namespace

CacheEntryState CheckCachedFile(const std::string& path) {
  if (!IsRegularFile(path)) return CacheEntryState::kAbsent;
  return Compare(path + ".fnv1a", [&] { return ChecksumLine(ReadFileToString(path)); });
}

CacheEntryState CheckCachedFolder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return CacheEntryState::kAbsent;
  return Compare(dir + "/" + kManifest, [&] { return ManifestText(dir); });
}

void ReportRemadeCacheEntry(CacheEntryState state, const std::string& owner, const std::string& what,
                            const std::string& path) {
  if (state == CacheEntryState::kDamaged) {
    Log().warn("{}: the cached {} {} is damaged (its checksum does not match); making it again", owner, what, path);
  } else if (state == CacheEntryState::kUnverified) {
    Log().info("{}: the cached {} {} has no checksum (an older occloop wrote it); making it again", owner, what, path);
  }
}

void WriteFileChecksum(const std::string& path) { WriteFileAtomic(path + ".fnv1a", ChecksumLine(ReadFileToString(path))); }

void WriteFileWithChecksum(const std::string& path, const std::string& contents) {
  WriteFileAtomic(path + ".fnv1a", ChecksumLine(contents));
  WriteFileAtomic(path, contents);
}

void WriteFolderManifest(const std::string& dir) { WriteFileAtomic(dir + "/" + kManifest, ManifestText(dir)); }

}  // namespace occloop
