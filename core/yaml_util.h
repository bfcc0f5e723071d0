// Validated YAML reading: every key read is recorded, unknown keys and wrong
// types are InputErrors naming the file, the key path and the expected type.
//
//   YamlMap m = YamlMap::LoadFile("scenarios/cut_in.yaml");
//   std::string name = m.Required<std::string>("name");
//   double dur = m.Optional<double>("duration_s", 30.0);
//   YamlMap ego = m.Map("ego");
//   ...
//   ego.Finish();  m.Finish();   // throws on unknown keys
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <set>
#include <vector>

#include "core/error.h"

namespace occloop {

template <class T>
struct YamlTypeName { static const char* Get(); };

class YamlMap {
 public:
  /// @throws InputError if the file is missing, malformed or not a mapping.
  static YamlMap LoadFile(const std::string& path);
  /// @throws InputError if text is malformed or not a mapping.
  static YamlMap LoadString(const std::string& text, const std::string& file_label);

  YamlMap(YAML::Node node, std::string file, std::string path);

  bool Has(const std::string& key) const;
  /// @throws InputError when missing or of the wrong type.
  template <class T> T Required(const std::string& key);
  /// @throws InputError when present with the wrong type.
  template <class T> T Optional(const std::string& key, T default_value);
  template <class T> std::optional<T> Maybe(const std::string& key);
  /// A list of scalars. @throws InputError when not a sequence of T.
  template <class T> std::vector<T> List(const std::string& key, bool required = false);

  /// A nested mapping. @throws InputError if missing (when required) or not a mapping.
  YamlMap Map(const std::string& key);
  std::optional<YamlMap> MaybeMap(const std::string& key);
  /// A sequence of mappings (empty if absent).
  std::vector<YamlMap> MapList(const std::string& key);
  /// The raw node (marks the key as used).
  YAML::Node Raw(const std::string& key);

  /// @throws InputError naming the first key that was never read.
  void Finish() const;
  /// @throws InputError for this map's key path.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string KeyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::vector<std::string> Keys() const;

 private:
  template <class T> T Convert(const YAML::Node& n, const std::string& key) const;
  /// A key as text. @throws InputError for a key that is a list or a mapping.
  std::string KeyText(const YAML::Node& key) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string> used_;
};

// ---- template implementation ----

template <class T>
T YamlMap::Convert(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) Fail(key, std::string("expected ") + YamlTypeName<T>::Get() + ", got a " + (n.IsMap() ? "mapping" : n.IsSequence() ? "sequence" : "null"));
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    Fail(key, std::string("expected ") + YamlTypeName<T>::Get() + ", got '" + n.Scalar() + "'");
  }
}

template <class T>
T YamlMap::Required(const std::string& key) {
  used_.insert(key);
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) Fail(key, std::string("missing required key (expected ") + YamlTypeName<T>::Get() + ")");
  return Convert<T>(n, key);
}

template <class T>
T YamlMap::Optional(const std::string& key, T default_value) {
  used_.insert(key);
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) return default_value;
  return Convert<T>(n, key);
}

template <class T>
std::optional<T> YamlMap::Maybe(const std::string& key) {
  used_.insert(key);
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) return std::nullopt;
  return Convert<T>(n, key);
}

template <class T>
std::vector<T> YamlMap::List(const std::string& key, bool required) {
  used_.insert(key);
  YAML::Node n = node_[key];
  std::vector<T> out;
  if (!n.IsDefined() || n.IsNull()) {
    if (required) Fail(key, std::string("missing required key (expected a list of ") + YamlTypeName<T>::Get() + ")");
    return out;
  }
  if (!n.IsSequence()) Fail(key, std::string("expected a list of ") + YamlTypeName<T>::Get());
  for (size_t i = 0; i < n.size(); ++i) out.push_back(Convert<T>(n[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace occloop
