// One description of a configuration struct for every archive (Drake's
// name_value.h / Serialize pattern). A struct lists its fields once:
//
//   struct TrackerLimits {
//     double max_accel_mps2 = 3.0;
//     template <typename Archive>
//     void Serialize(Archive* a) { a->Visit(OCCLOOP_NVP(max_accel_mps2)); }
//   };
//
// and each archive (core/yaml_archive.h: YamlReadArchive parses, and
// YamlWriteArchive writes) walks that list. A field is a scalar (bool, an
// integer, a floating-point number, std::string) or a struct with its own
// Serialize (a nested mapping). No yaml-cpp here: a header that describes
// its fields includes only this.
#pragma once

namespace occloop {

/// A field's name and its address, as Serialize hands it to an archive.
template <typename T>
class NameValue {
 public:
  using value_type = T;
  NameValue(const char* name, T* value) : name_(name), value_(value) {}
  const char* name() const { return name_; }
  T* value() const { return value_; }

 private:
  const char* name_;
  T* value_;
};

template <typename T>
NameValue<T> MakeNameValue(const char* name, T* value) {
  return NameValue<T>(name, value);
}

}  // namespace occloop

/// The field `x` of the struct being serialised, named as it is spelled.
#define OCCLOOP_NVP(x) ::occloop::MakeNameValue(#x, &(x))
