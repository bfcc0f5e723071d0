// NumPy `.npy` arrays and `.npz` archives (a zip of `.npy` members, as
// numpy.savez / numpy.savez_compressed write them), readable by numpy.load.
//
// Supported dtypes: uint8 ('|u1'), bool ('|b1'), uint16 ('<u2'),
// float32 ('<f4'), int64 ('<i8'); C order only. Data are little-endian raw
// bytes (the machines occloop runs on are little-endian).
//
// Writes are deterministic (fixed member timestamps, sorted by call order)
// and atomic (temporary name, then rename). Reader errors are InputErrors
// naming the file and the key (the array name inside an .npz).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace occloop {

enum class NpyDtype { kUint8, kBool, kUint16, kFloat32, kInt64 };

/// numpy's descr string: "|u1", "|b1", "<u2", "<f4", "<i8".
const char* NpyDescr(NpyDtype dtype);
/// "uint8", "bool", "uint16", "float32", "int64".
const char* NpyDtypeName(NpyDtype dtype);
size_t NpyItemSize(NpyDtype dtype);

template <class T> struct NpyDtypeOf;
template <> struct NpyDtypeOf<uint8_t> { static constexpr NpyDtype value = NpyDtype::kUint8; };
template <> struct NpyDtypeOf<bool> { static constexpr NpyDtype value = NpyDtype::kBool; };
template <> struct NpyDtypeOf<uint16_t> { static constexpr NpyDtype value = NpyDtype::kUint16; };
template <> struct NpyDtypeOf<float> { static constexpr NpyDtype value = NpyDtype::kFloat32; };
template <> struct NpyDtypeOf<int64_t> { static constexpr NpyDtype value = NpyDtype::kInt64; };

/// An n-dimensional array: dtype, shape and the raw C-order bytes. Value type.
struct NpyArray {
  NpyDtype dtype = NpyDtype::kUint8;
  std::vector<size_t> shape;   ///< empty = a scalar (one element)
  std::vector<uint8_t> bytes;  ///< num_elements() * item size

  size_t num_elements() const;
  /// "(200, 200, 16)".
  std::string ShapeString() const;

  /// Builds an array from typed values.
  /// @throws std::invalid_argument if values.size() disagrees with the shape.
  template <class T>
  static NpyArray From(std::vector<size_t> shape, const std::vector<T>& values);
  /// Bool arrays from bytes 0/1 (any nonzero byte is stored as 1).
  static NpyArray FromBoolBytes(std::vector<size_t> shape, const std::vector<uint8_t>& values);

  /// Typed copy of the values. @throws std::invalid_argument on a dtype mismatch.
  template <class T>
  std::vector<T> Values() const;
};

/// The .npy file bytes (format version 1.0, header padded to 64 bytes).
std::string EncodeNpy(const NpyArray& array);
/// Parses .npy bytes. `file` and `key` only label errors.
/// @throws InputError (file, key) on a bad magic, header, dtype, Fortran order or truncated data.
NpyArray DecodeNpy(const std::string& bytes, const std::string& file, const std::string& key);

/// @throws std::runtime_error on an IO failure.
void WriteNpy(const std::string& path, const NpyArray& array);
/// @throws InputError on a missing or malformed file.
NpyArray ReadNpy(const std::string& path);

/// Named arrays in the order they are written.
using NpzEntries = std::vector<std::pair<std::string, NpyArray>>;

/// Writes an .npz: member "<name>.npy" per entry, deflated when `compress`
/// (numpy.savez_compressed) or stored (numpy.savez). Deterministic bytes.
/// @throws std::invalid_argument on an empty or duplicate name,
///   std::runtime_error on an IO failure.
void WriteNpz(const std::string& path, const NpzEntries& entries, bool compress = true);

/// An opened .npz (all members decoded at open; they are small label arrays).
class NpzFile {
 public:
  /// @throws InputError naming the file when it is missing, not a zip
  ///   (e.g. truncated), or a member is not a valid .npy (naming the key).
  static NpzFile Open(const std::string& path);

  const std::string& path() const { return path_; }
  bool Has(const std::string& key) const { return arrays_.count(key) > 0; }
  std::vector<std::string> Keys() const;
  /// @throws InputError (file, key) when the key is missing.
  const NpyArray& Get(const std::string& key) const;
  /// The array, checked for dtype and shape.
  /// @throws InputError (file, key) naming expected and actual dtype/shape.
  const NpyArray& Require(const std::string& key, NpyDtype dtype, const std::vector<size_t>& shape) const;

 private:
  std::string path_;
  std::map<std::string, NpyArray> arrays_;
};

// ---- template implementation ----

template <class T>
NpyArray NpyArray::From(std::vector<size_t> shape, const std::vector<T>& values) {
  NpyArray a;
  a.dtype = NpyDtypeOf<T>::value;
  a.shape = std::move(shape);
  if (a.num_elements() != values.size()) {
    throw std::invalid_argument("NpyArray::From: shape " + a.ShapeString() + " has " +
                                std::to_string(a.num_elements()) + " elements, got " + std::to_string(values.size()));
  }
  a.bytes.resize(values.size() * sizeof(T));
  if constexpr (std::is_same_v<T, bool>) {
    for (size_t i = 0; i < values.size(); ++i) a.bytes[i] = values[i] ? 1 : 0;
  } else {
    if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  }
  return a;
}

template <class T>
std::vector<T> NpyArray::Values() const {
  if (dtype != NpyDtypeOf<T>::value) {
    throw std::invalid_argument(std::string("NpyArray::Values: array is ") + NpyDtypeName(dtype) + ", asked for " +
                                NpyDtypeName(NpyDtypeOf<T>::value));
  }
  std::vector<T> out(num_elements());
  if constexpr (std::is_same_v<T, bool>) {
    for (size_t i = 0; i < out.size(); ++i) out[i] = bytes[i] != 0;
  } else {
    if (!out.empty()) std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  }
  return out;
}

}  // namespace occloop
