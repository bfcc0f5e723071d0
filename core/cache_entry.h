// Integrity of cache entries (generated networks, demand folders, expert
// logs): each carries an FNV-1a checksum written after its content, and a
// reader trusts an entry only when the checksum matches. A damaged entry (a
// disk error, a truncated copy, a hand edit) is regenerated, never used.
#pragma once

#include <string>

namespace occloop {

/// Writes path + ".fnv1a" holding the checksum of the file's bytes.
/// @throws InputError when the file cannot be read, std::runtime_error on a write failure.
void WriteFileChecksum(const std::string& path);
/// True when the file and its checksum exist and agree.
bool FileChecksumMatches(const std::string& path);

/// Writes dir/MANIFEST.fnv1a: one "<checksum> <name>" line per other regular
/// file of the folder, by name. Write it last, before publishing the folder.
void WriteFolderManifest(const std::string& dir);
/// True when the manifest exists and lists exactly the folder's other files
/// with their current checksums.
bool FolderManifestMatches(const std::string& dir);

}  // namespace occloop
