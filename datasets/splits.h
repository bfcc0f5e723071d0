// nuScenes scene splits: for open-loop evaluation (--split) and training (--split).
//
// Official nuScenes splits (datasets/splits/*.txt, verbatim from
// nutonomy/nuscenes-devkit python-sdk/nuscenes/utils/splits.py, compiled into
// the library): "train" (700 scenes) and "val" (150) for v1.0-trainval,
// "test" (150) for v1.0-test, "mini_train" (8) and "mini_val" (2) for
// v1.0-mini. "all" selects every scene of the tree (e.g. an `occloop gen`
// export). Anything else is a file of scene names, one per line; blank lines
// and lines starting with '#' are ignored.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace occloop {

/// The scene names of an official split, or nullopt for an unknown name.
std::optional<std::vector<std::string>> OfficialSplit(const std::string& name);

/// Parses a scene list ("# comment" lines and blank lines skipped, names trimmed).
/// @throws InputError naming `file` and the line of a duplicate name.
std::vector<std::string> ParseSceneList(const std::string& text, const std::string& file);

/// Resolves --split: an official name (checked against the version as the
/// devkit does: train/val need a version ending in "trainval", test "test",
/// mini_* "mini"), "all" (returns an empty list = every scene) or a file.
/// @throws InputError for a version mismatch, a missing or empty file.
std::vector<std::string> ResolveSplit(const std::string& split, const std::string& version);

/// Scene names of a split file: one per line; blank lines and '#' lines
/// skipped; names trimmed.
/// @throws InputError naming the file: missing, empty, or a duplicate (with its line).
std::vector<std::string> ReadSceneList(const std::string& path);

}  // namespace occloop
