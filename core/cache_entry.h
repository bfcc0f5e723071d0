// Integrity of cache entries (generated networks, demand folders, expert
// logs): each carries an FNV-1a checksum written with its content, and a
// reader trusts an entry only when the checksum matches. A damaged entry (a
// disk error, a truncated copy, a hand edit) is regenerated, never used.
#pragma once

#include <string>

namespace occloop {

/// What a reader finds where a cache entry should be.
enum class CacheEntryState {
  kAbsent,      ///< nothing there
  kValid,       ///< content and checksum agree: use it
  kUnverified,  ///< content without a checksum (an older occloop wrote it): make it again
  kDamaged,     ///< the checksum does not match: make it again
};

/// The state of a file entry (its checksum in path + ".fnv1a").
CacheEntryState CheckCachedFile(const std::string& path);
/// The state of a folder entry (its manifest dir/MANIFEST.fnv1a).
CacheEntryState CheckCachedFolder(const std::string& dir);

/// Logs why an entry that is there is being made again: a warning when it is
/// damaged, an info line when it is unverified, nothing otherwise.
/// `what` names it ("network", "demand", "expert log"); `owner` is the file
/// the entry was made for (the scenario).
void ReportRemadeCacheEntry(CacheEntryState state, const std::string& owner, const std::string& what,
                            const std::string& path);

/// Writes path + ".fnv1a" holding the checksum of the file's bytes.
/// @throws InputError when the file cannot be read, std::runtime_error on a write failure.
void WriteFileChecksum(const std::string& path);
/// Writes the checksum first, then the contents (both atomically): a reader
/// that finds the file finds its checksum. @throws std::runtime_error on IO failure.
void WriteFileWithChecksum(const std::string& path, const std::string& contents);

/// Writes dir/MANIFEST.fnv1a: one "<checksum> <name>" line per other regular
/// file of the folder, by name. Write it last, before publishing the folder.
void WriteFolderManifest(const std::string& dir);

}  // namespace occloop
