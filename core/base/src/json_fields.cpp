#include "decant/base/json_fields.h"

#include <climits>
#include <cmath>
#include <cstdint>

#include "decant/base/error.h"

namespace decant {

JsonFields::JsonFields(const nlohmann::json& object, std::string what, std::string path)
    : object_(object), what_(std::move(what)), path_(std::move(path)) {
  if (!object_.is_object()) Fail(path_.empty() ? "(top level)" : path_, "an object");
}

void JsonFields::Fail(const std::string& field, const std::string& expected) const {
  throw InputError(what_ + ": field '" + field + "': expected " + expected);
}

std::string JsonFields::Name(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string JsonFields::String(const std::string& key) const {
  if (!Has(key) || !object_[key].is_string()) Fail(Name(key), "a string");
  return object_[key].get<std::string>();
}

std::string JsonFields::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

namespace {

// Whether `v` is an integer JSON number that fits [min, max], read without narrowing.
bool IntegerIn(const nlohmann::json& v, long long min, long long max) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(max);
  if (v.is_number_integer()) {
    const long long n = v.get<long long>();
    return n >= min && n <= max;
  }
  return false;
}

}  // namespace

double JsonFields::Number(const std::string& key) const {
  if (!Has(key) || !object_[key].is_number()) Fail(Name(key), "a number");
  const double v = object_[key].get<double>();
  if (!std::isfinite(v)) Fail(Name(key), "a finite number");
  return v;
}

double JsonFields::Number(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

int JsonFields::Integer(const std::string& key) const {
  if (!Has(key) || !object_[key].is_number_integer()) Fail(Name(key), "an integer");
  return CheckedInt(object_[key], what_, Name(key));
}

int JsonFields::Integer(const std::string& key, int fallback) const {
  return Has(key) ? Integer(key) : fallback;
}

std::uint64_t JsonFields::Unsigned64(const std::string& key) const {
  // nlohmann reads 2^64 and above as a float and negative numbers as signed: both refused.
  if (!Has(key) || !object_[key].is_number_unsigned())
    Fail(Name(key), "an integer in [0, 18446744073709551615]");
  return object_[key].get<std::uint64_t>();
}

int CheckedInt(const nlohmann::json& value, const std::string& where, const std::string& field,
               int min, int max) {
  if (!IntegerIn(value, min, max)) {
    throw InputError(where + ": field '" + field + "': expected an integer in [" +
                     std::to_string(min) + ", " + std::to_string(max) + "]; got " + value.dump());
  }
  return static_cast<int>(value.get<long long>());
}

bool JsonFields::Boolean(const std::string& key, bool fallback) const {
  if (!Has(key)) return fallback;
  if (!object_[key].is_boolean()) Fail(Name(key), "true or false");
  return object_[key].get<bool>();
}

JsonFields JsonFields::Object(const std::string& key) const {
  if (!Has(key)) Fail(Name(key), "an object");
  return JsonFields(object_[key], what_, Name(key));
}

const nlohmann::json& JsonFields::Raw(const std::string& key) const {
  static const nlohmann::json null;
  return object_.contains(key) ? object_[key] : null;
}

}  // namespace decant
