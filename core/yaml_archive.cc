#include "core/yaml_archive.h"

#include "core/number_text.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace occloop {

std::string YamlScalarText(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  return ShortestDecimal(value);
}

std::string YamlScalarText(bool value) { return value ? "true" : "false"; }
std::string YamlScalarText(long long value) { return std::to_string(value); }
std::string YamlScalarText(unsigned long long value) { return std::to_string(value); }

std::string YamlWriteArchive::ToString() const {
  YAML::Emitter e;
  e << root_;
  return std::string(e.c_str()) + "\n";
}

std::vector<std::pair<std::string, std::string>> YamlLeaves(const YAML::Node& node, const std::string& prefix) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& kv : node) {
    const std::string key = prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar();
    if (kv.second.IsMap()) {
      for (auto& leaf : YamlLeaves(kv.second, key)) out.push_back(std::move(leaf));
    } else {
      out.emplace_back(key, kv.second.Scalar());
    }
  }
  return out;
}

}  // namespace occloop
