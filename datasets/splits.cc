#include "datasets/splits.h"

#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/io.h"

namespace occloop {

const std::map<std::string, std::string>& OfficialSplitTexts();  // splits_data.cc (generated)

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

}  // namespace

std::vector<std::string> ParseSceneList(const std::string& text, const std::string& file) {
  std::vector<std::string> out;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string name = Trim(line);
    if (name.empty() || name[0] == '#') continue;
    if (!seen.insert(name).second) {
      throw InputError(file, "line " + std::to_string(line_no), "scene '" + name + "' is listed twice");
    }
    out.push_back(name);
  }
  return out;
}

std::optional<std::vector<std::string>> OfficialSplit(const std::string& name) {
  const auto& texts = OfficialSplitTexts();
  auto it = texts.find(name);
  if (it == texts.end()) return std::nullopt;
  return ParseSceneList(it->second, "splits/" + name + ".txt");
}

std::vector<std::string> ResolveSplit(const std::string& split, const std::string& version) {
  if (split == "all") return {};
  if (auto official = OfficialSplit(split)) {
    std::string need;
    if (split == "train" || split == "val") need = "trainval";
    else if (split == "test") need = "test";
    else need = "mini";
    if (!EndsWith(version, need)) {
      throw InputError("--split", split, "the " + split + " split belongs to a version ending in '" + need +
                                             "', got --version " + version);
    }
    return *official;
  }
  if (!FileExists(split)) {
    throw InputError("--split", split, "expected train, val, test, mini_train, mini_val, all or a file of scene names");
  }
  std::vector<std::string> names = ParseSceneList(ReadFileToString(split), split);
  if (names.empty()) throw InputError(split, "", "the scene list is empty");
  return names;
}

std::vector<std::string> ReadSceneList(const std::string& path) {
  if (!FileExists(path)) throw InputError(path, "split", "no such file");
  std::vector<std::string> names = ParseSceneList(ReadFileToString(path), path);
  if (names.empty()) throw InputError(path, "split", "lists no scene");
  return names;
}

}  // namespace occloop
