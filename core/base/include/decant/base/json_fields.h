// Typed reads of JSON fields for files people write (container definitions, sequence meta,
// configurations). Every error names the file, the field and what was expected:
//   container definition 'x/container.json': field 'profile.segments': expected an integer
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace decant {

class JsonFields {
 public:
  // `what` names the file ("sequence meta 'run1/meta.json'"); `path` is this object's field path.
  JsonFields(const nlohmann::json& object, std::string what, std::string path = "");

  [[noreturn]] void Fail(const std::string& field, const std::string& expected) const;
  std::string Name(const std::string& key) const;
  bool Has(const std::string& key) const {
    return object_.contains(key) && !object_[key].is_null();
  }

  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  // A finite number (JSON has no NaN, but 1e999 parses as infinity).
  double Number(const std::string& key) const;
  double Number(const std::string& key, double fallback) const;
  // An integer that fits an int: 4294967297 is refused, never read as 1.
  int Integer(const std::string& key) const;
  int Integer(const std::string& key, int fallback) const;
  // A non-negative integer up to 2^64 - 1 (seeds): -1 and 2^64 are refused, not wrapped.
  std::uint64_t Unsigned64(const std::string& key) const;
  bool Boolean(const std::string& key, bool fallback) const;
  // An array of exactly N numbers.
  template <std::size_t N>
  std::array<double, N> Numbers(const std::string& key) const {
    const nlohmann::json& v = Raw(key);
    if (!v.is_array() || v.size() != N)
      Fail(Name(key), "an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out;
    for (std::size_t i = 0; i < N; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        Fail(Name(key), "an array of " + std::to_string(N) + " finite numbers");
      out[i] = v[i].get<double>();
    }
    return out;
  }
  JsonFields Object(const std::string& key) const;
  const nlohmann::json& Raw(const std::string& key) const;
  const std::string& what() const { return what_; }

 private:
  const nlohmann::json& object_;
  std::string what_;
  std::string path_;
};

// `value` as an int, or InputError "<where>: field '<field>': expected an integer in [min, max]"
// when it is not an integer or does not fit: for JSON read outside JsonFields.
int CheckedInt(const nlohmann::json& value, const std::string& where, const std::string& field,
               int min = INT32_MIN, int max = INT32_MAX);

}  // namespace decant
