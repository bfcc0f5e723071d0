// The two archives of a Serialize description (core/name_value.h): one
// parses a struct from YAML, one writes it, so that a file format and what
// run.yaml records cannot drift apart.
//
//   PlannerConfig c;                          // the defaults
//   YamlMap m = YamlMap::LoadFile(path);
//   YamlReadArchive(&m).Accept(&c);           // what the file sets, checked
//   YamlWriteArchive w;
//   w.Accept(c);                              // every field
//   std::string text = w.ToString();
//
// Reading: a field the mapping leaves out (or sets to null) keeps the value
// it had, so a file sets only what it changes. A key that names no field, a
// scalar of the wrong type ("expected a number, got 'fast'") and a mapping or
// list where a scalar belongs are InputErrors naming the file and the key
// path ("gate.max_jerk_mps3"), as YamlMap reports them.
//
// Writing: fields in Serialize's order, nested structs as nested mappings,
// numbers in the shortest text that reads back to the same value (0.1, 35,
// 1e-06; .nan, .inf and -.inf as YAML spells them), booleans true/false.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/name_value.h"
#include "core/yaml_util.h"

namespace occloop {

namespace internal {
template <typename T>
inline constexpr bool kIsYamlArchiveScalar = std::is_arithmetic_v<T> || std::is_same_v<T, std::string>;
}  // namespace internal

/// Fills a struct from a YAML mapping through its Serialize (see above).
class YamlReadArchive {
 public:
  /// Borrows `map` (its file and key path name the errors).
  explicit YamlReadArchive(YamlMap* map) : map_(map) {}

  /// object->Serialize(this), then the unknown-key check.
  /// @throws InputError for an unknown key or a value of the wrong type.
  template <typename T>
  void Accept(T* object) {
    object->Serialize(this);
    map_->Finish();
  }

  template <typename T>
  void Visit(const NameValue<T>& field) {
    if constexpr (internal::kIsYamlArchiveScalar<T>) {
      *field.value() = map_->Optional<T>(field.name(), *field.value());
    } else {
      std::optional<YamlMap> sub = map_->MaybeMap(field.name());
      if (sub) YamlReadArchive(&*sub).Accept(field.value());
    }
  }

 private:
  YamlMap* map_;
};

/// A number, boolean or string as YamlWriteArchive writes it.
std::string YamlScalarText(double value);
std::string YamlScalarText(bool value);
std::string YamlScalarText(long long value);
std::string YamlScalarText(unsigned long long value);
inline std::string YamlScalarText(const std::string& value) { return value; }

/// Writes a struct through its Serialize as a YAML mapping (see above).
class YamlWriteArchive {
 public:
  /// Adds every field of `object` to this archive's mapping.
  template <typename T>
  void Accept(const T& object) {
    T copy = object;  // Serialize hands out field addresses; the object stays untouched
    copy.Serialize(this);
  }

  template <typename T>
  void Visit(const NameValue<T>& field) {
    if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::string>) {
      root_[field.name()] = YamlScalarText(*field.value());
    } else if constexpr (std::is_floating_point_v<T>) {
      root_[field.name()] = YamlScalarText(static_cast<double>(*field.value()));
    } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
      root_[field.name()] = YamlScalarText(static_cast<long long>(*field.value()));
    } else if constexpr (std::is_integral_v<T>) {
      root_[field.name()] = YamlScalarText(static_cast<unsigned long long>(*field.value()));
    } else {
      YamlWriteArchive sub;
      sub.Accept(*field.value());
      root_[field.name()] = sub.root_;
    }
  }

  /// The mapping written so far (scalars as their text).
  const YAML::Node& node() const { return root_; }
  /// Block-style YAML of node(), ending in a newline.
  std::string ToString() const;

 private:
  YAML::Node root_{YAML::NodeType::Map};
};

/// Every scalar of a mapping as (key path, text), depth first in order:
/// ("gate.max_speed_mps", "35"). Keys below `prefix` when it is not empty.
std::vector<std::pair<std::string, std::string>> YamlLeaves(const YAML::Node& node, const std::string& prefix = "");

/// Where two values of one struct differ, as YamlWriteArchive writes them.
struct SerializedDifference {
  std::string key;  ///< key path of the first differing field ("gate.max_speed_mps")
  std::string a;    ///< its text in the first value
  std::string b;    ///< its text in the second
};

/// The first field (in Serialize's order) whose written text differs
/// between a and b; std::nullopt when they write the same YAML.
template <typename T>
std::optional<SerializedDifference> FirstSerializedDifference(const T& a, const T& b) {
  YamlWriteArchive wa, wb;
  wa.Accept(a);
  wb.Accept(b);
  const auto la = YamlLeaves(wa.node()), lb = YamlLeaves(wb.node());
  for (size_t i = 0; i < la.size() && i < lb.size(); ++i) {
    if (la[i] != lb[i]) return SerializedDifference{la[i].first, la[i].second, lb[i].second};
  }
  return std::nullopt;  // one description: both have the same keys
}

}  // namespace occloop
