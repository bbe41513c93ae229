#include "decant/base/json_fields.h"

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

double JsonFields::Number(const std::string& key) const {
  if (!Has(key) || !object_[key].is_number()) Fail(Name(key), "a number");
  return object_[key].get<double>();
}

double JsonFields::Number(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

int JsonFields::Integer(const std::string& key) const {
  if (!Has(key) || !object_[key].is_number_integer()) Fail(Name(key), "an integer");
  return object_[key].get<int>();
}

int JsonFields::Integer(const std::string& key, int fallback) const {
  return Has(key) ? Integer(key) : fallback;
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
